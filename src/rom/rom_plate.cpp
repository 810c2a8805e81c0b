#include "granular_hopper/rom/rom_plate.h"

#include <cmath>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::rom {

using core::FormatNumber;
using core::Interval;
using core::RequireIn;

namespace {
// The body's effective mass along its axis must stay above this share of its own: below it, inertial extra terms
// with negative coefficients would make the step blow up.
constexpr double kMinInertiaFraction = 0.05;
}  // namespace

namespace {
// No plate of a lab rig travels 10 m into a bed or moves at 100 m/s: a state beyond is a model run away.
constexpr double kMaxTravel_m = 10.0;
constexpr double kMaxSpeed_mps = 100.0;
}  // namespace

void PlateGeometry::Validate() const {
  // From a 1 g, 1 mm coupon to a 100 kg, 2 m rover foot: the range of rigs this model describes.
  RequireIn("plate mass", mass_kg, Interval::Closed(1e-3, 100.0), "kg");
  RequireIn("plate length", length_m, Interval::Closed(1e-3, 2.0), "m");
  RequireIn("plate width", width_m, Interval::Closed(1e-3, 2.0), "m");
  RequireIn("plate thickness", thickness_m, Interval::Closed(1e-3, 2.0), "m");
}

RomPlate::RomPlate(PlateGeometry plate, RomTerrain terrain, double dt_s, double gravity_mps2)
    : plate_(plate), terrain_(std::move(terrain)), dt_s_(dt_s), gravity_mps2_(gravity_mps2) {
  plate_.Validate();
  RequireIn("gravity", gravity_mps2, Interval::NonNegative(), "m/s^2");
  const double critical = terrain_.CriticalTimeStep(plate_.mass_kg);
  // Half the stability limit keeps the stiff unloading branch well resolved.
  const double limit = 0.5 * critical;
  if (!(dt_s > 0.0 && dt_s <= limit)) {
    throw core::InvalidArgument("time step dt = " + FormatNumber(dt_s) + " s is out of range: expected (0, " +
                                FormatNumber(limit) + "] s, half the critical step " + FormatNumber(critical) +
                                " s of the stiffest terrain law for a " + FormatNumber(plate_.mass_kg) + " kg plate");
  }
  Reset(1.57079632679489661923);
}

void RomPlate::Reset(double angle_rad) {
  RequireIn("drive angle", angle_rad, Interval::OpenClosed(0.0, 1.57079632679489661923), "rad");
  angle_rad_ = angle_rad;
  sin_a_ = std::sin(angle_rad);
  cos_a_ = std::cos(angle_rad);
  // The plate moves only along its axis, so its intrusion angle is the axis angle whenever it moves (and
  // IntrusionAngle's fallback when it does not): friction is fixed for the trial.
  mu_ = terrain_.Mu(angle_rad);
  terrain_.Reset();
  step_ = 0;
  state_ = core::PlateState{};  // added_mass_kg stays NaN unless the added-mass law is on
  last_normal_ = NormalForce{};
}

void RomPlate::SetAxisVelocity(double v_axis_mps) {
  RequireIn("axis velocity", v_axis_mps, Interval::Any(), "m/s");
  const double sin_a = std::sin(angle_rad_);
  const double cos_a = std::cos(angle_rad_);
  state_.v_axis_mps = v_axis_mps;
  state_.v_WPo_mps = Eigen::Vector3d(v_axis_mps * cos_a, 0.0, -v_axis_mps * sin_a);
}

BedLoad BedLoadAt(const RomTerrain& terrain, double angle_rad, double s_axis_m, double v_axis_mps) {
  return BedLoadAt(terrain, angle_rad, std::sin(angle_rad), std::cos(angle_rad), s_axis_m, v_axis_mps);
}

BedLoad BedLoadAt(const RomTerrain& terrain, double angle_rad, double sin_a, double cos_a, double s_axis_m,
                  double v_axis_mps) {
  const double v = v_axis_mps;
  const double z = s_axis_m * sin_a;
  const ContactState contact = terrain.StateAt(z, v * sin_a, v * cos_a, angle_rad, sin_a, cos_a);
  BedLoad load;
  load.normal = terrain.Normal(contact);
  const ExtraForces& extra = load.normal.extra;
  const double n = load.normal.total_N;
  // Co-moving grains (added mass) move with the plate along its axis: they add their mass to its inertia and take
  // the momentum of the grains that join them, k v_in^2 per unit depth (axis share: / sin a, times sin a).
  const auto& added = terrain.laws().added_mass;
  load.added_mass_kg = added && load.normal.in_contact ? added->Mass(z) : 0.0;
  const double k_a = added && load.normal.in_contact ? added->mass_per_depth_kg_per_m() : 0.0;
  const double flux_axis = v > 0.0 ? k_a * sin_a * v * v : 0.0;
  // An axis force f acts in the world as (f cos a, -f sin a).
  load.force_xz_N = Eigen::Vector2d(extra.tangential_N - flux_axis * cos_a, n + flux_axis * sin_a);
  // Accelerations: the co-moving grains' -m_a a along the axis; an inertial normal term's upward M_n a_in and a
  // tangential one's -M_t a_in along x, with a_in = a sin a.
  load.mass_xz_kg = Eigen::Vector2d(-load.added_mass_kg * cos_a - extra.tangential_mass_kg * sin_a,
                                    load.added_mass_kg * sin_a + extra.normal_mass_kg * sin_a);
  load.axis_mass_kg = -(load.mass_xz_kg.x() * cos_a - load.mass_xz_kg.y() * sin_a);
  load.axis_force_N = load.force_xz_N.x() * cos_a - load.force_xz_N.y() * sin_a;
  return load;
}

void RomPlate::Step(double drive_force_N) {
  const double m = plate_.mass_kg;
  const double sin_a = sin_a_;
  const double cos_a = cos_a_;
  const double s = state_.s_axis_m;
  const double v = state_.v_axis_mps;
  const double z = s * sin_a;

  const BedLoad load = BedLoadAt(terrain_, angle_rad_, sin_a, cos_a, s, v);
  const double n = load.normal.total_N;
  const double mu = mu_;
  const double m_eff = m + load.axis_mass_kg;
  if (!(m_eff > kMinInertiaFraction * m)) {
    throw core::SimulationError("ROM plate: the inertial extra terms give the plate an effective mass of " +
                                FormatNumber(m_eff) + " kg at step " + std::to_string(step_) + " (depth " +
                                FormatNumber(z) + " m): expected above " + FormatNumber(kMinInertiaFraction * m) +
                                " kg; a negative added mass cannot be integrated");
  }

  // Axis components: the drive, gravity (g sin a) and the bed's force but friction; friction acts along x.
  const double f_free = drive_force_N + m * gravity_mps2_ * sin_a + load.axis_force_N;
  // One division per step: the step is latency-bound, and the diagnosis runs it ~10^9 times.
  const double dt_per_m = dt_s_ / m_eff;
  const double v_free = v + dt_per_m * f_free;
  double f_friction_x = 0.0;  // horizontal friction force on the plate
  double v_next = v_free;
  if (cos_a > 1e-12 && mu > 0.0 && n > 0.0) {
    const double cap_axis = mu * n * cos_a;
    const double stop_axis = -v_free / dt_per_m;  // axis force that would stop the plate within this step
    const double f_axis = std::abs(stop_axis) <= cap_axis ? stop_axis : std::copysign(cap_axis, stop_axis);
    v_next = std::abs(stop_axis) <= cap_axis ? 0.0 : v_free + dt_per_m * f_axis;
    f_friction_x = f_axis / cos_a;
  }
  const double s_next = s + dt_s_ * v_next;
  // NaN fails the comparison too.
  if (!(std::abs(s_next) <= kMaxTravel_m && std::abs(v_next) <= kMaxSpeed_mps)) {
    const bool finite = std::isfinite(s_next) && std::isfinite(v_next);
    throw core::SimulationError(
        "ROM plate: " +
        (finite ? "the plate has left the physical range (" + FormatNumber(s_next) + " m along the axis at " +
                      FormatNumber(v_next) + " m/s; expected within " + FormatNumber(kMaxTravel_m) + " m and " +
                      FormatNumber(kMaxSpeed_mps) + " m/s: the coefficients or the drive are far beyond a real bed's)"
                : std::string("state is not finite")) +
        " at step " + std::to_string(step_) + " (t = " + FormatNumber(static_cast<double>(step_) * dt_s_) +
        " s, drive " + FormatNumber(drive_force_N) + " N, normal " + FormatNumber(n) + " N)");
  }
  ++step_;
  terrain_.Update(s_next * sin_a);
  last_normal_ = load.normal;

  core::PlateState& st = state_;
  st.t_s = static_cast<double>(step_) * dt_s_;
  st.s_axis_m = s_next;
  st.v_axis_mps = v_next;
  st.p_WPo_m = Eigen::Vector3d(s_next * cos_a, 0.0, -s_next * sin_a);
  st.v_WPo_mps = Eigen::Vector3d(v_next * cos_a, 0.0, -v_next * sin_a);
  st.drive_force_N = drive_force_N;
  core::FaceForce& bottom = st.face(core::PlateFace::kBottom);
  // Everything the bed does, the co-moving grains' reaction included, acts on the bottom face.
  const Eigen::Vector2d f_xz = load.force_xz_N + load.mass_xz_kg * ((v_next - v) / dt_s_);
  bottom.normal_W = Eigen::Vector3d(0.0, 0.0, f_xz.y());
  bottom.tangential_W = Eigen::Vector3d(f_friction_x + f_xz.x(), 0.0, 0.0);
  st.F_Po_W_N = bottom.normal_W + bottom.tangential_W;
  st.n_bottom_N = n;
  st.f_friction_N = std::abs(f_friction_x);
  if (terrain_.laws().added_mass) st.added_mass_kg = load.added_mass_kg;
}

std::string RomPlate::Describe() const {
  return "ROM terrain (" + terrain_.Describe() + "), plate " + FormatNumber(plate_.mass_kg) + " kg, dt " +
         FormatNumber(dt_s_) + " s";
}

}  // namespace granular_hopper::rom
