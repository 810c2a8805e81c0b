// One hop of the robot: release, stance, take-off, ballistic flight to touch-down, and its figures.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "granular_hopper/robot/hopper_dynamics.h"

namespace granular_hopper::robot {

enum class RobotPhase { kStanding = 0, kStance, kFlight, kLanded, kStuck };
const char* RobotPhaseName(RobotPhase phase);

struct HopOptions {
  double max_stance_s = 0.5;       // no take-off by then: the robot is stuck (efficiency 0)
  double flight_settle_s = 0.005;  // integrated after take-off (leg hitting its stop) before the ballistic flight
  // A hop whose stance and settle could take more steps is refused (simulation.max_steps); as the plate's trials.
  std::int64_t max_steps = core::kDefaultMaxTrialSteps;
  /// The steps stance and settle take at most at dt_s; throws InvalidArgument naming simulation.max_steps if that is
  /// more than max_steps.
  std::int64_t MaxIntegratedSteps(double dt_s) const;
};

/// Figures of one hop. Efficiency = kinetic energy of the centre of mass after take-off / energy the drive used
/// up to take-off (the paper's index); 0 when the robot never takes off (took_off false).
/// A landing pitched further than this from level puts the body, not the foot, on the ground first [rad].
constexpr double kUprightPitchRad = M_PI / 4;

struct HopResult {
  bool took_off = false;
  double efficiency = 0.0;
  double kinetic_energy_J = 0.0;        // (1/2) M |v_com|^2 at take-off
  double total_kinetic_energy_J = 0.0;  // including rotation and the leg's own motion
  double energy_used_J = 0.0;
  double takeoff_time_s = 0.0;
  Vec2 takeoff_velocity_mps = Vec2::Zero();  // of the centre of mass, world (x forward, z up)
  double takeoff_angle_rad = 0.0;            // of that velocity above the horizontal
  double slip_m = 0.0;                       // horizontal travel of the sole centre from release to take-off
  double sinkage_m = 0.0;                    // deepest sole point during stance, below the initial surface
  double standing_sinkage_m = 0.0;           // sinkage under the robot's weight before release
  double peak_foot_force_N = 0.0;            // largest bed force on the foot (normal and friction)
  double mean_mu_eff = 0.0;                  // sum |F_t| dt / sum N dt over the stance
  double jump_height_m = 0.0;                // ballistic apex of the centre of mass above its take-off height
  double jump_distance_m = 0.0;              // centre of mass, ballistic, back to its take-off height
  double landing_x_m = 0.0;                  // sole centre at touch-down, from its position at release
  double flight_time_s = 0.0;                // take-off to touch-down
  // Body pitch rate (+ nose up) the flight turns at: the body's once the leg has settled on its stop after take-off
  // (the stop's impact turns the body); NaN until then.
  double takeoff_pitch_rate_radps = std::numeric_limits<double>::quiet_NaN();
  double touchdown_pitch_rad = 0.0;  // body pitch when the sole reaches the surface, wrapped to (-pi, pi]
  bool lands_upright = false;        // that pitch within kUprightPitchRad of level: the robot lands on its foot
                                     // (otherwise its body meets the ground and landing_x is only where the sole
                                     // would have)
  double normal_work_J = 0.0;    // work of the bed's normal forces on the foot up to take-off (< 0: lost to the bed)
  double friction_work_J = 0.0;  // work of friction up to take-off (< 0: lost sliding)
};

/// Everything about the robot at one instant of a hop, for publishing and recording.
struct HopSample {
  double t_s = 0.0;  // since release
  RobotPhase phase = RobotPhase::kStance;
  HopperKinematics k;
  Vec2 v_WBo_mps = Vec2::Zero();  // velocity of the body origin
  double w_B_radps = 0.0;         // body pitch rate, CCW in x-z
  FootContact contact;            // empty in the ballistic flight
  double beta_rad = 0.0, betad_radps = 0.0;
  Vec2 leg_axis_W = Vec2(0.0, -1.0);  // unit vector hip -> ankle
  double leg_length_m = 0.0;          // hip to ankle
  double leg_force_N = 0.0;           // the drive's, along the leg axis (spring or actuator)
  double leg_command_N = 0.0;         // a controller's commanded force on top of it
  double energy_used_J = 0.0;         // drive energy spent so far
};

/// The robot's current instant (standing, or any step of a hop) tagged with its phase.
HopSample SampleOf(const HopperDynamics& robot, RobotPhase phase);

/// The bed's wrench on the foot at a sample, as the robot's recordings carry it: (F_x [N], F_z [N], moment about the
/// sole centre counter-clockwise in x-z [N m]), world axes; zero off the bed.
Eigen::Vector3d FootWrenchOf(const HopSample& s);

/// What an IMU at the body origin with the body's axes (base_link) reads at a sample: the specific force
/// f_B = R_BW (a_WBo - g_W) averaged over the interval since the sample before (an accelerometer's output is the
/// mean over its sample period, which also spares it the contact's step-to-step jitter), and the pitch rate
/// (counter-clockwise in x-z, nose up). Two samples at one instant read as at rest in acceleration.
struct ImuReading {
  Vec2 f_B_mps2 = Vec2::Zero();  // x forward, z up, of the body
  double w_B_radps = 0.0;
  /// As the recordings carry it: (f_x [m/s^2], f_z [m/s^2], pitch rate [rad/s]).
  Eigen::Vector3d AsVector() const { return {f_B_mps2.x(), f_B_mps2.y(), w_B_radps}; }
};
ImuReading ImuBetween(const HopSample& before, const HopSample& now, double gravity_mps2);

/// Steps a hop one physics step at a time (the ROS node publishes between steps); SimulateHop runs it through.
class Hop {
 public:
  /// Stands the robot at kick-off angle theta (thrust from the horizontal, forward) and releases the leg.
  Hop(HopperDynamics& robot, double kick_angle_rad, LegDrive drive,
      const std::optional<core::KickoffProfile>& profile = std::nullopt, HopOptions options = {});
  /// One physics step in stance or settle; the ballistic flight is solved in closed form once settled.
  void Step();
  bool Done() const { return phase_ == RobotPhase::kLanded || phase_ == RobotPhase::kStuck; }
  RobotPhase phase() const { return phase_; }
  const HopResult& result() const { return result_; }
  const HopperDynamics& robot() const { return robot_; }
  /// Whether the hop ended in a ballistic flight with a touch-down (then the flight accessors below apply).
  bool HasFlight() const { return flight_.has_value(); }
  /// Time the closed-form flight starts (the end of the settle; the robot's state stays there) and touch-down [s].
  double FlightStart() const;
  double Touchdown() const;
  /// Link poses during the ballistic flight at time t_s (clamped to [FlightStart, Touchdown]): the settled robot
  /// carried rigidly, its centre of mass on the parabola, turning at its pitch rate. Throws if !HasFlight().
  HopperKinematics FlightKinematics(double t_s) const;
  /// The current instant (stance and settle, or the end of the hop), or an instant of the ballistic flight.
  HopSample Sample() const;
  HopSample FlightSample(double t_s) const;
  /// Horizontal position of the sole centre at release; slip is measured from it.
  double ReleaseSoleX() const { return release_sole_x_m_; }

 private:
  void RecordTakeoff();
  void Fly();
  struct Flight {
    HopperKinematics k0;  // at the start of the ballistic flight
    double t0_s = 0.0, touchdown_s = 0.0, phid_radps = 0.0;
  };
  HopperDynamics& robot_;
  std::optional<Flight> flight_;
  HopOptions options_;
  RobotPhase phase_ = RobotPhase::kStance;
  HopResult result_;
  HopResult at_takeoff_;
  bool settling_ = false;
  double settle_start_s_ = 0.0;
  double release_sole_x_m_ = 0.0;
  double sum_ft_dt_ = 0.0, sum_n_dt_ = 0.0;
};

HopResult SimulateHop(HopperDynamics& robot, double kick_angle_rad, LegDrive drive,
                      const std::optional<core::KickoffProfile>& profile = std::nullopt, HopOptions options = {});

}  // namespace granular_hopper::robot
