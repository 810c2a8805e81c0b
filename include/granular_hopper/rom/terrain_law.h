// Reduced-order terrain at the foot scale (paper §II.C): separate, composable force laws.
//
// Like LAMMPS GRANULAR's normal/damping/tangential/rolling pieces, each law is its own class that validates
// its coefficients on construction, and RomTerrain composes whichever are enabled. Depth z is measured
// downwards from the initial surface [m]; v_in is the velocity into the bed (dz/dt) [m/s].
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "granular_hopper/rom/extra_term.h"

namespace granular_hopper::rom {

/// Quasi-static bearing resistance growing with depth (hydrostatic-like): F = k z while loading virgin bed.
class DepthSpring {
 public:
  explicit DepthSpring(double stiffness_N_per_m);
  double stiffness_N_per_m() const { return k_; }
  double Force(double depth_m) const { return depth_m > 0.0 ? k_ * depth_m : 0.0; }

 private:
  double k_;
};

/// Permanent deformation: below the deepest point reached the bed responds only through a much stiffer
/// elastic branch, so unloading gives little rebound and leaves a crater.
class PlasticUnloading {
 public:
  explicit PlasticUnloading(double unloading_stiffness_N_per_m);
  double unloading_stiffness_N_per_m() const { return k_u_; }
  /// Force at depth z on the elastic branch through (max_depth, peak_force); zero once the plate leaves it.
  double Force(double depth_m, double max_depth_m, double peak_force_N) const;
  /// Depth at which that branch reaches zero force: the bottom of the crater left behind.
  double PermanentDepth(double max_depth_m, double peak_force_N) const;

 private:
  double k_u_;
};

/// Viscous resistance F = c v_in (either sign: it also resists leaving the bed, until the contact opens).
class ViscousDamper {
 public:
  explicit ViscousDamper(double damping_Ns_per_m);
  double damping_Ns_per_m() const { return c_; }
  double Force(double v_in_mps) const { return c_ * v_in_mps; }

 private:
  double c_;
};

/// Inertial resistance: momentum handed to the grains ahead of the plate, F = (drag + depth_gain * z_p) v_in^2
/// while moving into the bed, where z_p is the permanent deformation so far (the crater depth). depth_gain = 0
/// is the constant-coefficient v^2 drag of Katsuragi and Durian (drag = m / d1). It is a drag, not a
/// co-moving (added) mass: it adds no inertia to the plate.
class InertialDrag {
 public:
  InertialDrag(double drag_Ns2_per_m2, double depth_gain_Ns2_per_m3);
  double drag_Ns2_per_m2() const { return b0_; }
  double depth_gain_Ns2_per_m3() const { return b1_; }
  double Force(double v_in_mps, double crater_depth_m) const;

 private:
  double b0_;
  double b1_;
};

/// Co-moving grain mass growing with depth (the added-mass region of the paper's Fig. 8): m_a = mass_per_depth * z
/// while the plate is in the bed. Its reaction on the plate is d(m_a v)/dt: m_a times the plate's acceleration plus
/// the momentum handed to grains joining it, v_in^2 dm_a/dz, while moving in. Unlike InertialDrag it adds inertia.
class AddedMass {
 public:
  explicit AddedMass(double mass_per_depth_kg_per_m);
  double mass_per_depth_kg_per_m() const { return k_; }
  double Mass(double depth_m) const { return depth_m > 0.0 ? k_ * depth_m : 0.0; }

 private:
  double k_;
};

/// mu(theta) by linear interpolation in the intrusion angle, held constant beyond the first and last entry.
class FrictionTable {
 public:
  /// angles_rad strictly increasing within [0, pi/2]; mu each within [0, 2]; same length, at least one entry.
  FrictionTable(std::vector<double> angles_rad, std::vector<double> mu);
  double Mu(double angle_rad) const;
  const std::vector<double>& angles_rad() const { return angles_rad_; }
  const std::vector<double>& mu() const { return mu_; }

 private:
  std::vector<double> angles_rad_;
  std::vector<double> mu_;
};

/// Coulomb friction at the plate's bottom face: a fixed coefficient, a table in the intrusion angle, or the smooth
/// power law mu(theta) = mu_max cos(theta)^exponent (two coefficients that predict an angle no trial was run at).
class CoulombFriction {
 public:
  static CoulombFriction Fixed(double mu);
  static CoulombFriction Table(FrictionTable table);
  /// mu_max within [0, 2], exponent within (0, 10].
  static CoulombFriction Power(double mu_max, double exponent);
  double Mu(double intrusion_angle_rad) const;
  bool is_table() const { return table_.has_value(); }
  std::string Describe() const;

 private:
  CoulombFriction() = default;
  double mu_ = 0.0;
  double exponent_ = 0.0;  // > 0: the power law, with mu_ its mu_max
  std::optional<FrictionTable> table_;
};

/// The enabled laws; an absent law contributes nothing.
struct RomTerrainLaws {
  std::optional<DepthSpring> spring;
  std::optional<PlasticUnloading> plasticity;  // requires spring, with unloading stiffness >= its stiffness
  std::optional<ViscousDamper> damper;
  std::optional<InertialDrag> inertial;
  std::optional<AddedMass> added_mass;  // acts through the body's inertia: RomPlate applies it, not Normal()
  std::optional<CoulombFriction> friction;
  std::vector<ExtraTerm> extra;  // generic terms; inertial ones act through the body's inertia, as added_mass
};

/// The normal (vertical, upward) force of the bed on the plate and what each law contributed [N].
struct NormalForce {
  double spring_N = 0.0;
  double damper_N = 0.0;
  double inertial_N = 0.0;
  double extra_N = 0.0;  // the generic normal terms that are not inertial
  ExtraForces extra;     // every generic term at this state (zero out of contact), for the body's other axes
  double total_N = 0.0;  // sum clamped at zero: the bed pushes, it never pulls
  bool in_contact = false;
};

/// Composed terrain with its plastic history (the deepest point reached and the force it carried).
class RomTerrain {
 public:
  explicit RomTerrain(RomTerrainLaws laws);
  void Reset();
  /// The contact state at depth z with this terrain's deepest point so far (sin and cos of the angle given, or not).
  ContactState StateAt(double depth_m, double v_in_mps, double v_slip_mps, double angle_rad) const;
  ContactState StateAt(double depth_m, double v_in_mps, double v_slip_mps, double angle_rad, double sin_angle,
                       double cos_angle) const;
  /// Normal force at a contact state (with the generic terms' other parts); does not change the history.
  NormalForce Normal(const ContactState& s) const;
  /// Normal force of a vertical intrusion at depth z and velocity v_in (no slip).
  NormalForce Normal(double depth_m, double v_in_mps) const;
  /// Records the new depth after a step (moves the deepest point when the plate goes deeper).
  void Update(double depth_m);
  /// Friction coefficient at the given intrusion angle; 0 when friction is off.
  double Mu(double intrusion_angle_rad) const;
  /// Depth of the bed surface under the plate: 0, or the crater bottom once the bed has yielded [m].
  double SurfaceDepth() const;
  /// Largest stable explicit step for a body of mass_kg on the stiffest enabled law [s]; inf if none limits it.
  double CriticalTimeStep(double mass_kg) const;
  double max_depth_m() const { return max_depth_m_; }
  const RomTerrainLaws& laws() const { return laws_; }
  std::string Describe() const;

 private:
  RomTerrainLaws laws_;
  double max_depth_m_ = 0.0;
  double peak_spring_N_ = 0.0;
};

}  // namespace granular_hopper::rom
