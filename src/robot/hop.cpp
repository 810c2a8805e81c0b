#include "granular_hopper/robot/hop.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::robot {

const char* RobotPhaseName(RobotPhase phase) {
  switch (phase) {
    case RobotPhase::kStanding:
      return "standing";
    case RobotPhase::kStance:
      return "stance";
    case RobotPhase::kFlight:
      return "flight";
    case RobotPhase::kLanded:
      return "landed";
    case RobotPhase::kStuck:
      return "stuck";
  }
  return "?";
}

std::int64_t HopOptions::MaxIntegratedSteps(double dt_s) const {
  core::RequireIn("time step", dt_s, core::Interval::Positive(), "s");
  const double steps = std::ceil((max_stance_s + flight_settle_s) / dt_s - 1e-9);
  if (!(steps <= static_cast<double>(max_steps))) {
    throw core::InvalidArgument("a hop's stance (up to " + core::FormatShort(max_stance_s) + " s) and settle (" +
                                core::FormatShort(flight_settle_s) + " s) take up to " + core::FormatCount(steps) +
                                " steps of " + core::FormatShort(dt_s) +
                                " s, more than simulation.max_steps = " + std::to_string(max_steps) +
                                ": shorten simulation.max_stance_time or raise simulation.max_steps");
  }
  return static_cast<std::int64_t>(steps);
}

Hop::Hop(HopperDynamics& robot, double kick_angle_rad, LegDrive drive,
         const std::optional<core::KickoffProfile>& profile, HopOptions options)
    : robot_(robot), options_(options) {
  core::RequireIn("kick-off angle", kick_angle_rad, core::Interval::OpenClosed(0.0, M_PI / 2), "rad");
  core::RequireIn("max stance time", options.max_stance_s, core::Interval::Positive(), "s");
  core::RequireIn("flight settle time", options.flight_settle_s, core::Interval::NonNegative(), "s");
  options.MaxIntegratedSteps(robot.params().dt_s);
  robot_.Stand(kick_angle_rad - M_PI / 2);
  const HopperKinematics k = robot_.Kinematics();
  release_sole_x_m_ = k.p_W_sole_centre.x();
  result_.standing_sinkage_m = -k.p_W_sole_centre.y();
  robot_.Release(drive, profile);
}

void Hop::RecordTakeoff() {
  const HopperKinematics k = robot_.Kinematics();
  HopResult& r = result_;
  r.took_off = true;
  r.takeoff_time_s = robot_.state().t_s;
  r.takeoff_velocity_mps = k.v_W_com;
  r.takeoff_angle_rad = std::atan2(k.v_W_com.y(), k.v_W_com.x());
  r.kinetic_energy_J = 0.5 * robot_.TotalMass() * k.v_W_com.squaredNorm();
  r.total_kinetic_energy_J = robot_.KineticEnergy();
  r.energy_used_J = robot_.DriveWork();
  r.efficiency = r.energy_used_J > 0.0 ? r.kinetic_energy_J / r.energy_used_J : 0.0;
  r.slip_m = k.p_W_sole_centre.x() - release_sole_x_m_;
  r.mean_mu_eff = sum_n_dt_ > 0.0 ? sum_ft_dt_ / sum_n_dt_ : 0.0;
  const double g = robot_.params().gravity_mps2;
  const double vz = k.v_W_com.y();
  r.jump_height_m = g > 0.0 && vz > 0.0 ? vz * vz / (2.0 * g) : 0.0;
  r.jump_distance_m = g > 0.0 && vz > 0.0 ? 2.0 * vz * k.v_W_com.x() / g : 0.0;
  at_takeoff_ = r;
}

void Hop::Step() {
  if (Done()) return;
  robot_.Step();
  const FootContact& c = robot_.contact();
  const double dt = robot_.dt_s();
  HopResult& r = result_;
  const double t = robot_.state().t_s;
  if (c.in_contact) {
    r.sinkage_m = std::max(r.sinkage_m, c.max_depth_m);
    r.peak_foot_force_N = std::max(r.peak_foot_force_N, std::hypot(c.n_N, c.f_friction_N));
    sum_ft_dt_ += std::abs(c.f_friction_N) * dt;
    sum_n_dt_ += c.n_N * dt;
    if (phase_ == RobotPhase::kStance) {
      r.normal_work_J += c.normal_power_W * dt;
      r.friction_work_J += c.friction_power_W * dt;
    }
    if (settling_) {  // touched again before the flight was clear: still in stance
      settling_ = false;
      phase_ = RobotPhase::kStance;
    }
  } else if (!settling_ && phase_ == RobotPhase::kStance) {
    const HopperKinematics k = robot_.Kinematics();
    if (k.v_W_com.y() > 0.0 && k.v_W_sole_centre.y() >= 0.0) {
      RecordTakeoff();
      settling_ = true;
      settle_start_s_ = t;
      phase_ = RobotPhase::kFlight;
    }
  }
  if (settling_ && t - settle_start_s_ >= options_.flight_settle_s) {
    settling_ = false;
    Fly();
    return;
  }
  if (phase_ == RobotPhase::kStance && t > options_.max_stance_s) {
    phase_ = RobotPhase::kStuck;
    r.took_off = false;
    r.efficiency = 0.0;
  }
}

void Hop::Fly() {
  // Free flight: the centre of mass follows a parabola and, the leg now resting on its stop, the robot turns as one
  // rigid body at its current pitch rate. Touch-down is the first time a sole corner reaches the initial surface.
  const HopperKinematics k = robot_.Kinematics();
  const double g = robot_.params().gravity_mps2;
  const Vec2 c0 = k.p_W_com, v0 = k.v_W_com;
  const double phid = robot_.state().qd[2];
  result_.takeoff_pitch_rate_radps = phid;
  const HopperModel& m = robot_.params().model;
  const double foot_angle = k.sole_angle_rad;
  const Vec2 sole_c = k.p_W_sole_centre;
  const Vec2 half(0.5 * m.sole_length_m, 0.0);
  const Vec2 corners[2] = {sole_c + Rotate(foot_angle, half) - c0, sole_c - Rotate(foot_angle, half) - c0};
  auto lowest = [&](double t) {
    const Vec2 c = c0 + v0 * t + Vec2(0.0, -0.5 * g * t * t);
    double z = 1e9;
    for (const Vec2& r : corners) z = std::min(z, (c + Rotate(phid * t, r)).y());
    return z;
  };
  // The sole leaves from the bottom of its crater, below the initial surface: touch-down is the first crossing of
  // z = 0 downwards after the sole has risen above it, or, for a hop too low to clear it, of the take-off height
  // after the apex. March in 1 ms steps to the crossing, then bisect it.
  const double z_floor = std::min(0.0, lowest(0.0));
  const double t_apex = g > 0.0 ? std::max(0.0, v0.y() / g) : 0.0;
  const double t_max = 60.0;    // s; no hop of this robot flies longer
  const double t_march = 1e-3;  // s; marching step to bracket the crossing
  double t_lo = 0.0, t_hi = 0.0;
  bool above = false, found = false;
  while (t_hi < t_max && g > 0.0) {
    t_lo = t_hi;
    t_hi += t_march;
    const double z = lowest(t_hi);
    above = above || z > 0.0;
    const double level = above ? 0.0 : z_floor;
    if ((above || t_hi > t_apex) && z <= level) {
      found = true;
      break;
    }
  }
  const double level = above ? 0.0 : z_floor;
  if (!found) {
    phase_ = RobotPhase::kLanded;
    result_.flight_time_s = std::numeric_limits<double>::infinity();
    return;
  }
  for (int i = 0; i < 40; ++i) {
    const double mid = 0.5 * (t_lo + t_hi);
    (lowest(mid) <= level ? t_hi : t_lo) = mid;
  }
  const double t = t_hi;
  HopResult& r = result_;
  r.flight_time_s = (robot_.state().t_s - r.takeoff_time_s) + t;
  const Vec2 c = c0 + v0 * t + Vec2(0.0, -0.5 * g * t * t);
  r.landing_x_m = (c + Rotate(phid * t, sole_c - c0)).x() - release_sole_x_m_;
  r.touchdown_pitch_rad = std::remainder(robot_.state().q[2] + phid * t, 2.0 * M_PI);
  r.lands_upright = std::abs(r.touchdown_pitch_rad) <= kUprightPitchRad;
  phase_ = RobotPhase::kLanded;
  flight_ = Flight{k, robot_.state().t_s, robot_.state().t_s + t, phid};
}

double Hop::FlightStart() const {
  if (!flight_) throw core::InvalidArgument("hop: no ballistic flight (the hop is not over or never landed)");
  return flight_->t0_s;
}

double Hop::Touchdown() const {
  if (!flight_) throw core::InvalidArgument("hop: no ballistic flight (the hop is not over or never landed)");
  return flight_->touchdown_s;
}

HopperKinematics Hop::FlightKinematics(double t_s) const {
  const double t0 = FlightStart();
  const Flight& f = *flight_;
  const double tau = std::clamp(t_s - t0, 0.0, f.touchdown_s - t0);
  const double g = robot_.params().gravity_mps2;
  const double turn = f.phid_radps * tau;
  const Vec2 c0 = f.k0.p_W_com;
  const Vec2 c = c0 + f.k0.v_W_com * tau + Vec2(0.0, -0.5 * g * tau * tau);
  auto carry = [&](const LinkPose2& p) { return LinkPose2{c + Rotate(turn, p.p_m - c0), p.angle_rad + turn}; };
  HopperKinematics k = f.k0;
  k.body = carry(f.k0.body);
  for (int i = 0; i < kNumLegLinks; ++i) k.leg[i] = carry(f.k0.leg[i]);
  k.p_W_com = c;
  k.v_W_com = f.k0.v_W_com + Vec2(0.0, -g * tau);
  const Vec2 r_sole = Rotate(turn, f.k0.p_W_sole_centre - c0);
  k.p_W_sole_centre = c + r_sole;
  k.v_W_sole_centre = k.v_W_com + f.phid_radps * Perp(r_sole);
  k.sole_angle_rad = f.k0.sole_angle_rad + turn;
  return k;
}

namespace {

void FillLeg(const HopperKinematics& k, HopSample& s) {
  const Vec2 hip_to_ankle = k.leg[static_cast<int>(LegLink::kFoot)].p_m - k.leg[static_cast<int>(LegLink::kThigh)].p_m;
  s.leg_length_m = hip_to_ankle.norm();
  if (s.leg_length_m > 0.0) s.leg_axis_W = hip_to_ankle / s.leg_length_m;
}

}  // namespace

HopSample SampleOf(const HopperDynamics& robot, RobotPhase phase) {
  HopSample s;
  s.t_s = robot.state().t_s;
  s.phase = phase;
  s.k = robot.Kinematics();
  s.v_WBo_mps = robot.state().qd.head<2>();
  s.w_B_radps = robot.state().qd[2];
  s.contact = robot.contact();
  s.beta_rad = robot.state().q[3];
  s.betad_radps = robot.state().qd[3];
  s.leg_force_N = robot.released() ? robot.LegForce() : 0.0;
  s.leg_command_N = robot.LegCommand();
  s.energy_used_J = robot.DriveWork();
  FillLeg(s.k, s);
  return s;
}

Eigen::Vector3d FootWrenchOf(const HopSample& s) {
  if (!s.contact.in_contact) return Eigen::Vector3d::Zero();
  return {s.contact.f_friction_N, s.contact.n_N, s.contact.moment_So_Nm};
}

ImuReading ImuBetween(const HopSample& before, const HopSample& now, double gravity_mps2) {
  const double dt = now.t_s - before.t_s;
  const Vec2 a_W = dt > 0.0 ? Vec2((now.v_WBo_mps - before.v_WBo_mps) / dt) : Vec2::Zero();
  ImuReading r;
  r.f_B_mps2 = Rotate(-now.k.body.angle_rad, a_W + Vec2(0.0, gravity_mps2));
  r.w_B_radps = now.w_B_radps;
  return r;
}

HopSample Hop::Sample() const { return SampleOf(robot_, phase_); }

HopSample Hop::FlightSample(double t_s) const {
  HopSample s;
  s.k = FlightKinematics(t_s);
  s.w_B_radps = flight_->phid_radps;
  s.v_WBo_mps = s.k.v_W_com + s.w_B_radps * Perp(s.k.body.p_m - s.k.p_W_com);
  s.t_s = std::clamp(t_s, FlightStart(), Touchdown());
  s.phase = s.t_s < Touchdown() ? RobotPhase::kFlight : phase_;
  s.beta_rad = robot_.state().q[3];  // the leg rests on its stop
  s.energy_used_J = robot_.DriveWork();
  FillLeg(s.k, s);
  return s;
}

HopResult SimulateHop(HopperDynamics& robot, double kick_angle_rad, LegDrive drive,
                      const std::optional<core::KickoffProfile>& profile, HopOptions options) {
  Hop hop(robot, kick_angle_rad, drive, profile, options);
  while (!hop.Done()) hop.Step();
  return hop.result();
}

}  // namespace granular_hopper::robot
