// Planar rigid-body dynamics of the hopper (body + one-degree-of-freedom linkage leg + foot) on the ROM terrain.
//
// Generalised coordinates q = (x, z, phi, beta): the body origin Bo in the world W (x forward, z up, the bed
// surface at z = 0), the body pitch phi (counter-clockwise in the x-z plane, i.e. nose up; a rotation of -phi
// about +y) and the leg's half-opening beta. The leg axis psi is held during a kick. Equations of motion by
// projecting each link's Newton-Euler equations onto q (Kane's method): M(q) qdd = Q - bias(q, qd), with the
// link kinematics and their beta-derivatives from the linkage solver by central differences. Semi-implicit Euler,
// contact forces from the state at the start of the step, except inertial extra terms (a mass of grains moving with
// a sole segment), which enter the mass matrix.
//
// The foot touches the bed through the ROM laws of the plate model, split over sole segments (each carries its
// share of every coefficient and its own plastic history: the crater moves with the foot, a simplification that
// holds while the foot slips less than a segment). Friction is one Coulomb contact at the centre of pressure,
// regularised by a stiff tangential spring so that sticking is resolved without an implicit solve.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/robot/foot_bed.h"
#include "granular_hopper/robot/leg_linkage.h"
#include "granular_hopper/robot/robot_model.h"
#include "granular_hopper/rom/terrain_config.h"
#include "granular_hopper/rom/terrain_law.h"

namespace granular_hopper::robot {

using Vec4 = Eigen::Matrix<double, 4, 1>;

/// Torsion spring at the hip on the leg's half-opening: U = k (beta - beta_rest)^2 / 2, wound to stored_energy.
/// A spring with hysteresis h returns (1 - h) of what it stores: it pushes with (1 - h) k (beta - beta_rest) while it
/// relaxes and with the full k while it is loaded (smoothed over kJointFrictionRateRadps of the deflection's rate).
/// The loss shows only when the spring is loaded during a hop: on a release alone it is the same as a spring
/// (1 - h) as stiff wound with (1 - h) of the energy.
struct LegSpring {
  double stiffness_Nm_per_rad = 25.0;
  double rest_angle_rad = 0.0;
  double stored_energy_J = 20.0;
  double hysteresis = 0.0;  // share of the stored energy the relaxing stroke does not return, [0, 0.95]
  double Energy(double beta_rad) const;
  /// Its torque on the opening at beta moving at betad [N m].
  double Torque(double beta_rad, double betad_radps) const;
  /// Half-opening at which the spring holds stored_energy_J (compressed side of rest).
  double WoundAngle() const;
  /// Throws InvalidArgument naming the field (negative energy, non-positive stiffness, hysteresis out of range).
  void Validate() const;
};

/// End stops of the stroke, stiff damped penalties: full extension at beta_min, full compression at beta_max.
struct LegStops {
  double extension_angle_rad = 0.2618;    // 15 deg
  double compression_angle_rad = 1.3963;  // 80 deg
  double stiffness_Nm_per_rad = 500.0;
  double damping_Nms_per_rad = 2.0;
  void Validate() const;
};

/// Losses in the linkage's joints, on the leg's opening: viscous damping and a Coulomb friction (smoothed over
/// kJointFrictionRate, so that a stroke reversing through rest is not a kink). Zero (the default) is a lossless
/// linkage.
struct LegJoint {
  double damping_Nms_per_rad = 0.0;
  double friction_Nm = 0.0;
  /// The torque on the opening at rate betad [N m] (opposing it).
  double Torque(double betad_radps) const;
  void Validate() const;
};
constexpr double kJointFrictionRateRadps = 0.2;

struct FootContactSpec {
  int segments = 8;
  double tangential_stiffness_N_per_m = 2.0e5;
  double tangential_damping_Ns_per_m = 100.0;
  // A compliant sole: an elastic pad between the foot and the bed, compressed by compliance x its normal force
  // [m/N] (0: a rigid sole). The bed sees the sole's depth less the pad's compression, at the sole's rate.
  double pad_compliance_m_per_N = 0.0;
  void Validate() const;
};

/// What drives the leg: the wound spring, or an actuator force along the leg axis following a profile
/// (the plate study's half sine), pushing foot and hip apart.
enum class LegDrive { kSpring, kForceProfile };

struct HopperState {
  double t_s = 0.0;
  Vec4 q = Vec4::Zero();   // x [m], z [m], phi [rad], beta [rad]
  Vec4 qd = Vec4::Zero();  // their rates
  Vec2 p_WBo() const { return q.head<2>(); }
};

/// The foot's contact over the last step.
struct FootContact {
  bool in_contact = false;
  int segments_in_contact = 0;  // sole segments on the ROM; grains touching the foot on a bed
  double n_N = 0.0;             // total normal (vertical) force of the bed
  double f_friction_N = 0.0;    // horizontal force of the bed: friction and tangential extra terms (+ forward)
  double mu = 0.0;              // coefficient used
  double intrusion_angle_rad = 0.0;
  Vec2 p_W_pressure = Vec2::Zero();  // centre of pressure
  double moment_So_Nm = 0.0;         // the bed's moment about the sole centre, counter-clockwise in x-z
  double max_depth_m = 0.0;          // deepest sole point below the initial surface
  double normal_power_W = 0.0;       // rate of work of the bed's normal forces on the foot (< 0: absorbed)
  double friction_power_W = 0.0;     // same for friction
};

/// Where the links are, in the world, for tf and for metrics.
struct HopperKinematics {
  LinkPose2 body;                           // body origin and pitch
  std::array<LinkPose2, kNumLegLinks> leg;  // URDF link frames in W
  Vec2 p_W_com = Vec2::Zero();
  Vec2 v_W_com = Vec2::Zero();
  Vec2 p_W_sole_centre = Vec2::Zero();
  Vec2 v_W_sole_centre = Vec2::Zero();
  double sole_angle_rad = 0.0;  // foot pitch in W
};

struct HopperParams {
  HopperModel model;
  LegSpring spring;
  LegStops stops;
  LegJoint joint;
  FootContactSpec foot;
  rom::RomTerrainConfig terrain;  // at the scale of the whole foot; rom::ShareAmong splits it over the segments
  double gravity_mps2 = 9.81;
  double dt_s = 2.0e-5;
};

class HopperDynamics {
 public:
  /// Throws InvalidArgument for bad parameters or a dt above half the stiffest contact's critical step. With a bed,
  /// the foot stands on it instead of the ROM terrain (params.terrain is not used) and the robot steps at the bed's
  /// time step: every step the bed's wrench on the foot enters the equations of motion and the foot's new pose
  /// enters the bed (two-way coupling at the bed's step).
  explicit HopperDynamics(HopperParams params, std::unique_ptr<FootBed> bed = nullptr);
  /// The largest ROM time step these parameters are stable with: half the critical step of the stiffest foot
  /// contact (terrain laws of the whole foot, or the tangential spring) on the foot's mass [s].
  static double StableTimeStep(const HopperParams& params);
  /// params with its step shortened, if need be, to 0.9 x StableTimeStep (a margin so that rounding never puts it
  /// just above): for a caller that fits or varies the contact laws, where the step is numerics, not the model.
  static HopperParams WithStableStep(HopperParams params);

  /// Stands the robot with the spring wound, the leg axis at psi (thrust angle theta = 90 deg + psi from the
  /// horizontal), the body level and the sole flat, sunk to static equilibrium under its weight. Throws
  /// InvalidArgument if the linkage cannot close over the stroke at this psi, or if the body would reach the
  /// ground before the foot (the foot would hang above the surface). On a bed the robot is set down on a fresh bed
  /// and settles, latched, until its foot carries its weight (to 1 %) at rest, or for the bed's SettleTimeMax();
  /// the settled robot and bed are kept per psi, so standing again at the same angle costs a copy.
  void Stand(double psi_rad);
  /// Unlatches the leg; with kForceProfile the profile's force drives it (and the spring is not wound).
  void Release(LegDrive drive, const std::optional<core::KickoffProfile>& profile = std::nullopt);
  void Step();
  /// Puts the robot in this state (a test's or a user's initial condition; the leg stays latched or released as it
  /// is). On a bed the foot moves there at the next step. Throws InvalidArgument for a non-finite state.
  void SetState(const HopperState& state);

  const HopperState& state() const { return s_; }
  const FootContact& contact() const { return contact_; }
  bool released() const { return released_; }
  double psi_rad() const { return psi_; }
  double dt_s() const { return p_.dt_s; }
  const HopperParams& params() const { return p_; }

  HopperKinematics Kinematics() const;
  double KineticEnergy() const;
  double SpringEnergy() const;
  double StopEnergy() const;
  /// A rover controller's actuator force along the leg axis [N] (+ pushes hip and foot apart), held until the next
  /// call (Stand() clears it) and acting on top of the drive once the leg is released. Throws InvalidArgument if not
  /// finite.
  void SetLegCommand(double force_N);
  double LegCommand() const { return leg_command_N_; }
  /// Energy the drive has put in so far: spring energy released, or actuator work, plus the commanded force's positive
  /// work.
  double DriveWork() const { return drive_work_J_ + command_work_J_; }
  /// The drive's force along the leg axis in the last step [N]: the actuator's (kForceProfile) or the spring's,
  /// without the commanded force.
  double LegForce() const { return leg_force_N_; }
  double TotalMass() const { return p_.model.TotalMass(); }
  /// The bed the foot stands on; null on the ROM terrain.
  const FootBed* bed() const { return bed_.get(); }
  /// The foot's sole centre, pitch and their rates now.
  FootMotion Foot() const;
  /// Standing on a bed: the sim time the last settle took.
  double settle_time_s() const { return settle_time_s_; }
  /// Called during a settle on a bed (every 1000 steps) with the sim time settled so far and its maximum.
  void SetSettleProgress(std::function<void(double settled_s, double max_s)> progress) {
    settle_progress_ = std::move(progress);
  }

 private:
  struct PointJet {  // body-frame position of a point and its derivatives in beta
    Vec2 r, dr, ddr;
  };
  struct LinkJet {
    PointJet com;
    double angle = 0.0, dangle = 0.0, ddangle = 0.0;
    double next_angle = 0.0;  // in a table: the next node's angle, unwrapped to lie within pi of this one's
  };
  struct Jets {
    LinkJet body;
    std::array<LinkJet, kNumLegLinks> leg;
    std::vector<PointJet> sole;  // segment centres
    PointJet axis;               // hip to ankle, for the leg axis drive
  };
  /// Kinematics tabulated in beta at one psi: the leg has one degree of freedom, so the linkage is solved once per
  /// table instead of three times per step. Immutable once built, and shared by every robot whose leg solves alike.
  struct JetTable {
    std::vector<Jets> nodes;
    double beta0 = 0.0, h = 0.0;
  };
  /// Solves the linkage at beta and beta +- a small step (central differences); false where it cannot be assembled.
  bool SolveJets(double beta, Jets& out) const;
  /// From the table (cubic Hermite between nodes), or SolveJets outside it.
  void ComputeJets(double beta, Jets& out) const;
  /// Every input SolveJets reads: robots with equal inputs share a table.
  std::vector<double> JetInputs() const;
  JetTable BuildJetTable() const;
  /// The table for the current psi: a robot's alike built before, or a new one.
  void UseJetTable();
  /// The bed's forces on the foot into Q; its inertial extra terms (grains moving with the sole) into M, since their
  /// force depends on the acceleration being solved for.
  void ComputeAndApplyContact(const Jets& j, Eigen::Matrix4d& M, Vec4& Q);
  /// The bed's wrench on the foot into Q (at the sole centre, and its moment on the foot's pitch).
  void ApplyBedLoad(const Jets& j, Vec4& Q);
  FootMotion FootOf(const Jets& j) const;
  PointJet SoleCentreJet(const Jets& j) const;
  /// Sets the robot down on a fresh bed and lets it settle (or takes the settled one kept for this psi).
  void SettleOnBed();
  /// The standing pose at psi with the sole flat on z = 0, spring wound, at rest; the drive's state cleared.
  void Place(double psi_rad);
  /// On the ROM: sinks the standing robot to its static sinkage and evaluates its contact.
  void StandOnRom(const Jets& j);
  /// With qdd = 0 a point still accelerates by this (velocity products), in W.
  Vec2 BiasAcceleration(const PointJet& pj) const;
  Vec2 PointVelocity(const PointJet& pj) const;
  Vec2 RotPhi(const Vec2& v) const;  // rotation by the current pitch
  Eigen::Matrix<double, 2, 4> PointJacobian(const PointJet& pj) const;
  Vec2 SoleSegmentOffset(int k) const;  // in the foot frame

  HopperParams p_;
  LegLinkage linkage_;
  std::shared_ptr<const JetTable> table_;  // for table_psi_
  double table_psi_ = std::numeric_limits<double>::quiet_NaN();
  mutable Jets jets_;    // scratch of Step()
  struct CoMovingMass {  // an inertial extra term's mass at a sole segment, for the step's metrics
    double mass_kg;
    Eigen::Matrix<double, 1, 4> jacobian_z;
    double bias_z_mps2, v_z_mps;
  };
  std::vector<CoMovingMass> co_moving_;   // scratch of Step()
  double cos_phi_ = 1.0, sin_phi_ = 0.0;  // of the step's pitch, for the Jacobians
  rom::RomTerrainLaws foot_laws_;  // the whole foot's: friction and the tangential extra terms act once, at the CoP
  std::vector<rom::RomTerrain> segment_terrain_;
  // A segment's pad: its compression at the last two steps [m], which predict this step's, and the slope of the
  // pad's equation there [-], which starts this step's solve without a probe.
  struct Pad {
    double d_m = 0.0, d_before_m = 0.0, slope = 0.0;
  };
  std::vector<Pad> pads_;
  HopperState s_;
  FootContact contact_;
  double psi_ = 0.0;
  bool released_ = false;
  LegDrive drive_ = LegDrive::kSpring;
  std::optional<core::KickoffProfile> profile_;
  double drive_work_J_ = 0.0;
  double leg_force_N_ = 0.0;
  double leg_command_N_ = 0.0;
  double command_work_J_ = 0.0;
  double spring_energy_at_release_J_ = 0.0;
  bool anchor_valid_ = false;
  double anchor_x_m_ = 0.0;
  std::int64_t step_ = 0;
  std::unique_ptr<FootBed> bed_;
  struct Settled {
    HopperState state;
    FootContact contact;
    std::unique_ptr<FootBed> bed;
    double settle_time_s;
  };
  std::map<double, Settled> settled_;  // per psi
  double settle_time_s_ = 0.0;
  std::function<void(double, double)> settle_progress_;
};

}  // namespace granular_hopper::robot
