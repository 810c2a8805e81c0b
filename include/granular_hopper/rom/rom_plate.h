// The force-driven plate on the reduced-order terrain: one degree of freedom along the drive axis.
#pragma once

#include <string>

#include "granular_hopper/core/plate_backend.h"
#include "granular_hopper/rom/terrain_law.h"

namespace granular_hopper::rom {

/// Rigid plate, 150 x 50 mm in the paper; only its mass enters the reduced-order dynamics.
struct PlateGeometry {
  double mass_kg = 0.585;  // steel, 150 x 50 x 10 mm (the LAMMPS anchor's choice; the paper gives none)
  double length_m = 0.150;
  double width_m = 0.050;
  double thickness_m = 0.010;
  /// Throws InvalidArgument naming the field unless every value is finite and positive.
  void Validate() const;
};

/// The bed's force on a plate moving along its drive axis at displacement s and velocity v, from the terrain's laws at
/// its current history, friction aside: F_W(x, z) = force_xz + mass_xz * a for an axis acceleration a (the co-moving
/// grains and inertial extra terms). The plate's step and the diagnosis (which evaluates the model at recorded
/// states) both go through it.
struct BedLoad {
  NormalForce normal;                                    // N caps Coulomb friction
  Eigen::Vector2d force_xz_N = Eigen::Vector2d::Zero();  // x, z
  Eigen::Vector2d mass_xz_kg = Eigen::Vector2d::Zero();  // x, z per unit axis acceleration [N s^2/m]
  double axis_force_N = 0.0;                             // force_xz along the axis (cos a, -sin a)
  double axis_mass_kg = 0.0;                             // -(mass_xz along the axis): the inertia the bed adds
  double added_mass_kg = 0.0;                            // of the added-mass law
};
BedLoad BedLoadAt(const RomTerrain& terrain, double angle_rad, double s_axis_m, double v_axis_mps);
/// The same with the angle's sine and cosine given (the plate's step has them).
BedLoad BedLoadAt(const RomTerrain& terrain, double angle_rad, double sin_a, double cos_a, double s_axis_m,
                  double v_axis_mps);

/// Semi-implicit Euler with exact Coulomb stick/slip: the normal force uses the state at the start of the
/// step, and the friction force is the one that stops the tangential motion within the step, capped at mu N.
class RomPlate final : public core::PlateBackend {
 public:
  /// Throws InvalidArgument for a bad geometry, gravity < 0, or dt above half the terrain's critical step.
  RomPlate(PlateGeometry plate, RomTerrain terrain, double dt_s, double gravity_mps2);

  void Reset(double angle_rad) override;
  void Step(double drive_force_N) override;
  double TimeStep() const override { return dt_s_; }
  const core::PlateState& State() const override { return state_; }
  std::string Describe() const override;

  /// Gives the plate a velocity along the axis without moving it (an impact, or a landing foot).
  void SetAxisVelocity(double v_axis_mps);

  const RomTerrain& terrain() const { return terrain_; }
  /// The normal-force breakdown of the last step (which law carried how much).
  const NormalForce& LastNormal() const { return last_normal_; }

 private:
  PlateGeometry plate_;
  RomTerrain terrain_;
  double dt_s_;
  double gravity_mps2_;
  double angle_rad_ = 0.0;
  double sin_a_ = 1.0, cos_a_ = 0.0;  // of angle_rad_, set by Reset
  double mu_ = 0.0;                   // friction at angle_rad_, set by Reset
  std::int64_t step_ = 0;
  core::PlateState state_;
  NormalForce last_normal_;
};

}  // namespace granular_hopper::rom
