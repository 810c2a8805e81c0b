#include "granular_hopper/diagnosis/concealed.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <random>
#include <stdexcept>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/diagnosis/compare.h"
#include "granular_hopper/diagnosis/recalibrate.h"
#include "granular_hopper/diagnosis/report.h"
#include "granular_hopper/robot/hop.h"
#include "granular_hopper/robot/hopper_frames.h"

namespace granular_hopper::diagnosis {

PlateRecording SimulateRecording(const PlateScenario& scenario, const TrialDesign& design, const RecordOptions& o,
                                 const std::string& source) {
  core::RequireIn("recording period", o.period_s, core::Interval::Positive(), "s");
  core::RequireIn("pose noise sigma", o.pose_sigma_m, core::Interval::NonNegative(), "m");
  core::RequireIn("terrain noise sigma", o.terrain_sigma_N, core::Interval::NonNegative(), "N");
  auto backend = MakePlateBackend(StableStep(scenario));
  const auto profile = core::KickoffProfile::HalfSine(design.f_max_N, design.t_end_s, core::DegToRad(design.angle_deg));
  core::PlateTrial trial(*backend, profile, o.post_drive_s);
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  PlateRecording r;
  r.source = source;
  r.command_N.topic = "/plate/command";
  r.position_m.topic = "/plate/pose";
  if (o.with_terrain) r.terrain_N = Stream{"/plate/terrain_wrench", {}, {}};
  auto stamp = [&](double t) {
    r.command_N.t_s.push_back(t);
    r.position_m.t_s.push_back(t);
    if (r.terrain_N) r.terrain_N->t_s.push_back(t);
  };
  // The plate at rest before the drive, its sensors as noisy as during the trial. Their noise comes from a stream of
  // its own, so that the trial's samples are the same however long the rest recorded before it.
  std::mt19937 rest_rng(o.seed + 104729u);
  for (int i = -o.pre_samples; i < 0; ++i) {
    stamp(o.offset_s + i * o.period_s);
    const double px = unit(rest_rng), pz = unit(rest_rng), fx = unit(rest_rng), fz = unit(rest_rng);
    r.command_N.v.push_back(Eigen::Vector3d::Zero());
    r.position_m.v.push_back(o.pose_sigma_m * Eigen::Vector3d(px, 0.0, pz));
    if (r.terrain_N) r.terrain_N->v.push_back(o.terrain_sigma_N * Eigen::Vector3d(fx, 0.0, fz));
  }
  core::RequireIn("pose delay", o.pose_delay_s, core::Interval::Closed(0.0, 1.0), "s");
  core::RequireIn("depth gain", o.depth_gain, core::Interval::OpenClosed(0.0, 10.0));
  const auto every = std::max<std::int64_t>(1, std::llround(o.period_s / trial.TimeStep()));
  const auto delay = static_cast<std::size_t>(std::llround(o.pose_delay_s / o.period_s));
  std::vector<Eigen::Vector3d> true_pose;  // in recording order, for the delayed pose stream
  while (true) {
    const core::PlateState& s = trial.State();
    stamp(o.offset_s + s.t_s);
    r.command_N.v.push_back(s.drive_force_N * profile.Axis_W());
    // Drawn in this order on every sample, whether or not a sigma is zero, so a recording's noise does not depend
    // on which other noise is switched on.
    const double px = unit(rng), pz = unit(rng), fx = unit(rng), fz = unit(rng);
    true_pose.push_back(s.p_WPo_m);
    Eigen::Vector3d p = true_pose[true_pose.size() > delay ? true_pose.size() - 1 - delay : 0];
    p.z() *= o.depth_gain;
    r.position_m.v.push_back(p + o.pose_sigma_m * Eigen::Vector3d(px, 0.0, pz));
    if (r.terrain_N) r.terrain_N->v.push_back(s.F_Po_W_N + o.terrain_sigma_N * Eigen::Vector3d(fx, 0.0, fz));
    if (trial.Done()) break;
    trial.StepUntil(trial.StepIndex() + every);
  }
  return r;
}

HopRecording SimulateHopRecording(const RobotScenario& scenario, const TrialDesign& design, const RecordOptions& o,
                                  const std::string& source) {
  core::RequireIn("recording period", o.period_s, core::Interval::Positive(), "s");
  core::RequireIn("pose noise sigma", o.pose_sigma_m, core::Interval::NonNegative(), "m");
  core::RequireIn("angle noise sigma", o.angle_sigma_rad, core::Interval::NonNegative(), "rad");
  core::RequireIn("foot wrench noise sigma", o.terrain_sigma_N, core::Interval::NonNegative(), "N");
  core::RequireIn("foot moment noise sigma", o.moment_sigma_Nm, core::Interval::NonNegative(), "N m");
  core::RequireIn("pose delay", o.pose_delay_s, core::Interval::Closed(0.0, 1.0), "s");
  const Model model(scenario);
  robot::HopperDynamics robot(robot::HopperDynamics::WithStableStep(model.robot_params()));
  HopKickoff kick;
  kick.t_s = o.offset_s;
  kick.angle_rad = core::DegToRad(design.angle_deg);
  const bool profile_drive = scenario.drive == "profile";
  kick.drive = profile_drive ? HopKickoff::Drive::kForceProfile : HopKickoff::Drive::kSpring;
  if (profile_drive) kick.profile = core::KickoffProfile::HalfSine(design.f_max_N, design.t_end_s, kick.angle_rad);
  robot::Hop hop(robot, kick.angle_rad, profile_drive ? robot::LegDrive::kForceProfile : robot::LegDrive::kSpring,
                 kick.profile, scenario.hop);
  HopRecording r;
  r.source = source;
  r.kickoffs.push_back(kick);
  r.leg_command_N.topic = "/hopper/leg_command";
  if (!o.with_body && !o.with_imu)
    throw core::InvalidArgument("a hop recording needs the body's pose or an IMU (with_body or with_imu)");
  if (o.with_body) r.body_pose = Stream{"/hopper/body_pose", {}, {}};
  if (o.with_foot) r.foot_pose = Stream{"/hopper/foot_pose", {}, {}};
  if (o.with_terrain) r.foot_wrench = Stream{"/hopper/foot_wrench", {}, {}};
  if (o.with_imu) r.imu = Stream{"/hopper/imu", {}, {}};
  core::RequireIn("IMU acceleration noise sigma", o.imu_accel_sigma_mps2, core::Interval::NonNegative(), "m/s^2");
  core::RequireIn("IMU rate noise sigma", o.imu_rate_sigma_radps, core::Interval::NonNegative(), "rad/s");
  std::mt19937 rng(o.seed), onboard_rng(o.seed + 7919u);  // poses and wrench; IMU and joints
  std::normal_distribution<double> unit(0.0, 1.0);
  const double g = robot.params().gravity_mps2;
  std::optional<robot::HopSample> before;  // the IMU's previous sample
  const robot::HopperModel& urdf = robot.params().model;
  std::vector<std::string> joint_names;  // every joint of the leg's tree, as the simulator publishes them
  if (o.with_joints) joint_names.assign(urdf.names.joints.begin(), urdf.names.joints.end());
  const auto delay = static_cast<std::size_t>(std::llround(o.pose_delay_s / o.period_s));
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> true_poses;  // body, foot, for the delayed pose streams
  auto record = [&](double t, const robot::HopSample& s) {
    // Drawn in this order on every sample, whether or not a sigma is zero (see SimulateRecording).
    double u[9];
    for (double& x : u) x = unit(rng);
    true_poses.push_back({{s.k.body.p_m.x(), s.k.body.p_m.y(), s.k.body.angle_rad},
                          {s.k.p_W_sole_centre.x(), s.k.p_W_sole_centre.y(), s.k.sole_angle_rad}});
    const auto& [body, foot] = true_poses[true_poses.size() > delay ? true_poses.size() - 1 - delay : 0];
    if (r.body_pose) {
      r.body_pose->t_s.push_back(t);
      r.body_pose->v.push_back(body +
                               Eigen::Vector3d(o.pose_sigma_m * u[0], o.pose_sigma_m * u[1], o.angle_sigma_rad * u[2]));
    }
    if (r.foot_pose) {
      r.foot_pose->t_s.push_back(t);
      r.foot_pose->v.push_back(foot +
                               Eigen::Vector3d(o.pose_sigma_m * u[3], o.pose_sigma_m * u[4], o.angle_sigma_rad * u[5]));
    }
    if (r.foot_wrench) {
      r.foot_wrench->t_s.push_back(t);
      r.foot_wrench->v.push_back(robot::FootWrenchOf(s) + Eigen::Vector3d(o.terrain_sigma_N * u[6],
                                                                          o.terrain_sigma_N * u[7],
                                                                          o.moment_sigma_Nm * u[8]));
    }
    // The rover's own sensors draw from their own noise stream: recordings without them keep the noise they had.
    const auto q = joint_names.empty() ? std::array<double, robot::kNumLegLinks>{} : robot::JointPositions(urdf, s.k);
    for (std::size_t j = 0; j < joint_names.size(); ++j) {
      Stream& js = r.joints[joint_names[j]];
      js.topic = "/joint_states";
      js.t_s.push_back(t);
      js.v.emplace_back(q[j] + o.joint_sigma_rad * unit(onboard_rng), 0.0, 0.0);
    }
    if (r.imu) {
      const double a = unit(onboard_rng), b = unit(onboard_rng), w = unit(onboard_rng);
      r.imu->t_s.push_back(t);
      r.imu->v.push_back(
          robot::ImuBetween(before ? *before : s, s, g).AsVector() +
          Eigen::Vector3d(o.imu_accel_sigma_mps2 * a, o.imu_accel_sigma_mps2 * b, o.imu_rate_sigma_radps * w));
    }
    before = s;
  };
  // The robot standing, wound and latched, before the kick-off.
  const robot::HopSample standing = hop.Sample();
  for (int i = -o.pre_samples; i < 0; ++i) record(o.offset_s + i * o.period_s, standing);
  const double dt = robot.dt_s();
  // The leg command as the recording stamps it; applied, as a re-simulation applies it, from the step its stamp is
  // nearest.
  std::vector<std::pair<double, double>> commands;
  if (design.has_command()) {
    core::RequireIn("leg command", design.command_N, core::Interval::Closed(-1e4, 1e4), "N");
    core::RequireIn("leg command start", design.command_start_s, core::Interval::Closed(0.0, 10.0), "s");
    commands = {{design.command_start_s, design.command_N}, {design.command_end_s, 0.0}};
    for (const auto& [t, f] : commands) {
      r.leg_command_N.t_s.push_back(o.offset_s + t);
      r.leg_command_N.v.emplace_back(f, 0.0, 0.0);
    }
  }
  std::size_t next_command = 0;
  for (int i = 0;; ++i) {
    const double t = i * o.period_s;
    while (!hop.Done() && robot.state().t_s + 0.5 * dt < t) {
      while (next_command < commands.size() && commands[next_command].first <= robot.state().t_s + 0.5 * dt)
        robot.SetLegCommand(commands[next_command++].second);
      hop.Step();
    }
    if (hop.Done() && (!hop.HasFlight() || t >= hop.Touchdown())) {
      record(o.offset_s + (hop.HasFlight() ? hop.Touchdown() : robot.state().t_s),
             hop.HasFlight() ? hop.FlightSample(hop.Touchdown()) : hop.Sample());
      break;
    }
    record(o.offset_s + t, hop.Done() ? hop.FlightSample(t) : hop.Sample());
  }
  return r;
}

namespace {

// Trials at three angles, each at two drive levels: every fold of leave-one-trial-out keeps every angle, so a
// held-out trial tests a term rather than an angle the fit never saw (without a 90 deg trial, stiffness and
// friction trade off freely).
std::vector<TrialDesign> StandardDesign() {
  return {{90.0, 500.0, 0.1}, {90.0, 350.0, 0.1}, {60.0, 500.0, 0.1},
          {60.0, 350.0, 0.1}, {30.0, 500.0, 0.1}, {30.0, 350.0, 0.1}};
}

// The paper's own design: one trial at each angle.
std::vector<TrialDesign> OnePerAngle() { return {{90.0, 500.0, 0.1}, {60.0, 500.0, 0.1}, {30.0, 500.0, 0.1}}; }

void Miscalibrate(ConcealedCase& c, const std::string& name, double factor) {
  const double v = GetRomParameter(c.truth, name);
  SetRomParameter(c.model, name, v * factor);
  c.truth_values[name] = v;
  c.model_values[name] = v * factor;
  c.concealment.push_back(name + " miscalibrated at the same time: the model has " + core::FormatShort(v * factor) +
                          " where the truth has " + core::FormatShort(v));
}

// The hidden effect is one of the ROM's laws: the truth has it, the model has it switched off.
void HideLaw(ConcealedCase& c, const std::string& term) {
  c.hidden_term = term;
  c.expected_family = term;
  c.model = c.truth;
  rom::LawOfTerm(term)->enabled(c.model.terrain()) = false;
  c.without = c.model;
}

// The hidden effect is robot-side physics (a RobotParameterTable term): the truth's parameter at value, the model's
// at zero (the config leaves the effect out).
void HideRobotTerm(ConcealedCase& c, const std::string& parameter, double value, const std::string& formula) {
  const RobotParameterSpec* p = FindRobotParameter(parameter);
  if (!p || *p->term == '\0') throw core::InvalidArgument("'" + parameter + "' carries no robot-side term");
  p->slot(c.truth.robot()) = value;
  c.truth_values[parameter] = value;
  c.hidden_term = c.expected_family = p->term;
  c.hidden_formula = formula;
  c.model = c.truth;
  p->slot(c.model.robot()) = 0.0;  // off: the range of a fit excludes it
  c.without = c.model;
}

// A recording fault, not physics: the pose stream stamped delay_s late. The diagnosis must name it as such.
void HidePoseDelay(ConcealedCase& c, double delay_s, const std::string& words) {
  c.expected_verdict = "measurement";
  c.fault_kind = "pose_delay";
  c.fault_value = delay_s;
  c.record.pose_delay_s = delay_s;
  c.concealment.push_back(words);
}

// Grains moving with the robot's foot, 8 kg per metre of its depth, that the model leaves out.
void HideRobotAddedMass(ConcealedCase& c) {
  c.truth.terrain().added_mass.enabled = true;
  c.truth.terrain().added_mass.mass_per_depth_kg_per_m = 8.0;
  c.truth_values["added_mass.mass_per_depth"] = 8.0;
  HideLaw(c, "added_mass");
}

// The body's pose and an IMU on the body (a MEMS unit: 0.2 m/s^2 and 0.01 rad/s of noise at 1 kHz), no foot pose.
void WithImu(ConcealedCase& c) {
  c.record.with_foot = false;
  c.record.with_imu = true;
  c.record.imu_accel_sigma_mps2 = 0.2;
  c.record.imu_rate_sigma_radps = 0.01;
  c.concealment[0] =
      "the body's pose and an IMU on the body (/hopper/imu, noise 0.2 m/s^2 and 0.01 rad/s), no foot pose or force";
}

// A rover with nothing but its IMU (no motion capture): the body's path is in the IMU's channels alone.
void WithImuOnly(ConcealedCase& c) {
  WithImu(c);
  c.record.with_body = false;
  c.concealment.erase(std::remove_if(c.concealment.begin(), c.concealment.end(),
                                     [](const std::string& line) { return line.rfind("pose noise", 0) == 0; }),
                      c.concealment.end());
  c.concealment[0] =
      "only an IMU on the body is recorded (/hopper/imu, noise 0.2 m/s^2 and 0.01 rad/s): no pose of the body or "
      "the foot, no foot force";
}

// Hops whose controller pulls the leg in for a while in stance, harder than the spring pushes it (~270 N at the
// start of the stroke of config/robot_rom.yaml): the spring is loaded again, which a release alone never does.
std::vector<TrialDesign> CommandedHops() {
  return {{60.0, 0.0, 0.0, -300.0, 0.0, 0.01}, {48.0, 0.0, 0.0, -400.0, 0.005, 0.015}};
}

// The hidden effect is a term the truth has beyond the model: an extra term of a form the ROM may have no law for.
void HideExtra(ConcealedCase& c, const std::string& family, rom::ExtraTerm term, const std::string& words) {
  c.hidden_term = family;
  c.expected_family = family;
  c.without = c.truth;
  c.model = c.truth;
  c.hidden_formula = words + ": " + term.Formula();
  c.truth_values["extra " + term.name()] = term.coefficient();
  c.truth.terrain().extra_terms.push_back(std::move(term));
}

// The bed's force recorded too (a force sensor under the plate, 2 N noise): the effect's signature is in the force.
void WithForceSensor(ConcealedCase& c) {
  c.record.with_terrain = true;
  c.record.terrain_sigma_N = 2.0;
  c.concealment[0] = "/plate/terrain_wrench recorded with 2 N noise: the effect is below the pose noise in the motion";
}

// The hidden effect is the truth's friction law: the model has a fixed mu of 0.5 in its place.
void HideFriction(ConcealedCase& c) {
  c.hidden_term = c.expected_family = "angle_dependent_friction";
  c.model = c.truth;
  c.model.terrain().friction.mode = "fixed";
  c.model.terrain().friction.mu = 0.5;
  c.without = c.model;
  c.model_values["friction.mu"] = 0.5;
}

// mu above the model's fixed value at 30 deg and below it at 60 deg: their mean is the model's 0.5.
void HideFrictionTable(ConcealedCase& c) {
  RomTerrainConfig& t = c.truth.terrain();
  t.friction.mode = "table";
  t.friction.table_angle_deg = {30.0, 60.0};
  t.friction.table_mu = {0.62, 0.38};
  c.truth_values["friction.mu@30"] = 0.62;
  c.truth_values["friction.mu@60"] = 0.38;
  HideFriction(c);
}

// The truth's friction is a smooth curve in the angle that is neither the model's table nor its power law,
// tabulated every 10 deg so that it is the curve, not a table of the design's angles.
void HideFrictionCurve(ConcealedCase& c, const std::function<double(double)>& mu_of_deg, const std::string& words) {
  RomTerrainConfig& t = c.truth.terrain();
  t.friction.mode = "table";
  t.friction.table_angle_deg.clear();
  t.friction.table_mu.clear();
  for (int deg = 0; deg <= 90; deg += 10) {
    t.friction.table_angle_deg.push_back(deg);
    t.friction.table_mu.push_back(mu_of_deg(deg));
  }
  HideFriction(c);
  c.hidden_formula = words + " (" + core::FormatShort(mu_of_deg(30.0)) + " at 30 deg, " +
                     core::FormatShort(mu_of_deg(60.0)) + " at 60 deg)";
  for (double deg : {30.0, 60.0}) c.truth_values["friction.mu@" + core::FormatShort(deg)] = mu_of_deg(deg);
}

using rom::ExtraTerm;
using rom::Feature;
using rom::TermDirection;

// Permanent deformation as support lost while withdrawing: the truth's spring alone (which would rebound the plate
// elastically after the drive) less share x k x feature while moving out.
void HideUnloadingLoss(ConcealedCase& c, const std::string& name, Feature feature, double share,
                       const std::string& words) {
  c.truth.terrain().plasticity.enabled = false;
  const double k = c.truth.terrain().spring.stiffness_N_per_m;
  HideExtra(c, "plastic_deformation", ExtraTerm(name, TermDirection::kNormal, {feature}, -share * k, false, true),
            words);
}

struct CaseSpec {
  const char* name;
  const char* group;
  void (*build)(ConcealedCase& c);
  bool robot = false;  // a robot case: built on a robot scenario, recorded as hops
};

// Hops at six kick-off angles: the robot's spring release reads nothing but the angle, so the angles are what the
// design varies, and each fold of leave-one-hop-out predicts an angle it has not seen.
std::vector<TrialDesign> HopDesign() {
  std::vector<TrialDesign> d;
  for (double angle : {80.0, 72.0, 64.0, 56.0, 48.0, 40.0}) d.push_back({angle, 0.0, 0.0});
  return d;
}

const std::vector<CaseSpec>& CaseTable() {
  static const std::vector<CaseSpec> table{
      {"viscous_damping", "named",
       [](ConcealedCase& c) {
         c.truth.terrain().damper.enabled = true;
         c.truth.terrain().damper.damping_Ns_per_m = 25.0;
         c.truth_values["damper.damping"] = 25.0;
         HideLaw(c, "viscous_damping");
         Miscalibrate(c, "spring.stiffness", 1.5);
       }},
      {"velocity_squared_drag", "named",
       [](ConcealedCase& c) {
         // The model's rate dependence is a linear damper, which absorbs much of the truth's quadratic drag.
         c.truth.terrain().inertial.enabled = true;
         c.truth.terrain().inertial.drag_Ns2_per_m2 = 300.0;
         c.truth_values["inertial.drag"] = 300.0;
         HideLaw(c, "velocity_squared_drag");
         c.model.terrain().damper.enabled = true;
         c.model.terrain().damper.damping_Ns_per_m = 150.0;
         c.concealment.push_back(
             "the model has a linear damper (150 N s/m) in place of the drag: recalibrated, it takes up most of the "
             "rate dependence");
         Miscalibrate(c, "spring.stiffness", 0.7);
       }},
      {"added_mass", "named",
       [](ConcealedCase& c) {
         c.truth.terrain().added_mass.enabled = true;
         c.truth.terrain().added_mass.mass_per_depth_kg_per_m = 8.0;
         c.truth_values["added_mass.mass_per_depth"] = 8.0;
         HideLaw(c, "added_mass");
         // Noise above the effect: the co-moving mass moves depth and slip by 1.2 and 1.7 mm RMS, the noise is 2 mm.
         c.record.pose_sigma_m = 2e-3;
         c.concealment[1] = "pose noise sigma 2 mm on x and z: more than the effect's RMS in either channel";
         Miscalibrate(c, "inertial.drag", 0.7);
       }},
      {"plastic_deformation", "named",
       [](ConcealedCase& c) {
         // Unloading 10x stiffer than loading would rebound the plate; 500x gives 1 to 2 mm, about the noise.
         c.truth.terrain().plasticity.enabled = true;
         c.truth.terrain().plasticity.unloading_stiffness_N_per_m = 2.0e5;
         c.truth_values["plasticity.unloading_stiffness"] = 2.0e5;
         HideLaw(c, "plastic_deformation");
         Miscalibrate(c, "inertial.drag", 1.4);
       }},
      {"depth_dependent_resistance", "named",
       [](ConcealedCase& c) {
         // The plastic branch needs the spring, so this truth has the spring alone, without plasticity.
         c.truth.terrain().plasticity.enabled = false;
         c.truth.terrain().spring.stiffness_N_per_m = 1500.0;
         c.truth_values["spring.stiffness"] = 1500.0;
         HideLaw(c, "depth_dependent_resistance");
         Miscalibrate(c, "inertial.drag", 0.7);
       }},
      {"angle_dependent_friction", "named",
       [](ConcealedCase& c) {
         HideFrictionTable(c);
         c.concealment.push_back(
             "the effect's sign varies across trials: mu is 0.12 above the model's fixed 0.5 at 30 deg and 0.12 "
             "below it at 60 deg, so a fixed mu fits their mean");
         Miscalibrate(c, "spring.stiffness", 1.3);
       }},
      {"parameters_only", "null",
       [](ConcealedCase& c) {
         c.expected_verdict = "parameters_only";
         Miscalibrate(c, "spring.stiffness", 1.6);
         Miscalibrate(c, "inertial.drag", 0.6);
       }},
      {"consistent", "null", [](ConcealedCase& c) { c.expected_verdict = "consistent"; }},
      {"confounded", "confounded",
       [](ConcealedCase& c) {
         // A quadratic drag, seen in one short, moderate drive: the co-moving grains of an added mass hand over
         // momentum at the same rate, k v^2, and their inertia shows only under accelerations this trial does not
         // reach. The model has neither law.
         c.truth.terrain().inertial.enabled = true;
         c.truth.terrain().inertial.drag_Ns2_per_m2 = 300.0;
         c.truth_values["inertial.drag"] = 300.0;
         HideLaw(c, "velocity_squared_drag");
         c.expected_verdict = "confounded";
         c.confounded_terms = {"velocity_squared_drag", "added_mass"};
         c.trials = {{90.0, 500.0, 0.05}};
         c.concealment.push_back("a single trial: one 0.05 s drive of 500 N at 90 deg");
       }},
      // The ROM's named effects in functional forms other than its own laws.
      {"damping_growing_with_depth", "other_form",
       [](ConcealedCase& c) {
         HideExtra(c, "viscous_damping",
                   ExtraTerm("damping_z", TermDirection::kNormal, {Feature::kDepth, Feature::kVIn}, 2500.0),
                   "viscous damping that grows with depth, c z v");
         Miscalibrate(c, "spring.stiffness", 1.3);
       }},
      {"damping_moving_in_only", "other_form",
       [](ConcealedCase& c) {
         HideExtra(c, "viscous_damping",
                   ExtraTerm("damping_in", TermDirection::kNormal, {Feature::kVIn}, 40.0, true, false),
                   "viscous damping only while moving in, c v (v > 0)");
         Miscalibrate(c, "inertial.drag", 0.8);
       }},
      {"drag_growing_with_depth", "other_form",
       [](ConcealedCase& c) {
         c.truth.terrain().inertial.enabled = false;
         HideExtra(c, "velocity_squared_drag",
                   ExtraTerm("drag_z", TermDirection::kNormal, {Feature::kDepth, Feature::kVIn, Feature::kAbsVIn},
                             4000.0, true, false),
                   "inertial drag proportional to depth, b z v^2 while moving in");
         Miscalibrate(c, "spring.stiffness", 0.8);
       }},
      {"drag_both_ways", "other_form",
       [](ConcealedCase& c) {
         c.truth.terrain().inertial.enabled = false;
         HideExtra(c, "velocity_squared_drag",
                   ExtraTerm("drag_sym", TermDirection::kNormal, {Feature::kVIn, Feature::kAbsVIn}, 250.0),
                   "a quadratic drag that also resists withdrawal, b v |v|");
         Miscalibrate(c, "spring.stiffness", 1.2);
       }},
      {"constant_added_mass", "other_form",
       [](ConcealedCase& c) {
         HideExtra(c, "added_mass", ExtraTerm("m_const", TermDirection::kNormal, {Feature::kAccelIn}, 0.4),
                   "a co-moving grain mass independent of depth, m a");
         // Its 0.7 mm in depth is below the pose noise: a force sensor is what shows it.
         WithForceSensor(c);
         Miscalibrate(c, "inertial.drag", 0.85);
       }},
      {"added_mass_of_the_crater", "other_form",
       [](ConcealedCase& c) {
         HideExtra(c, "added_mass",
                   ExtraTerm("m_crater", TermDirection::kNormal, {Feature::kAccelIn, Feature::kMaxDepth}, 12.0),
                   "co-moving grains set by the crater's depth, k z_max a");
         WithForceSensor(c);
         Miscalibrate(c, "spring.stiffness", 1.2);
       }},
      {"stiffening_quadratic", "other_form",
       [](ConcealedCase& c) {
         HideExtra(c, "depth_dependent_resistance",
                   ExtraTerm("k_z2", TermDirection::kNormal, {Feature::kDepth, Feature::kDepth}, 2.0e4),
                   "bearing resistance growing with the square of depth, k z^2");
         Miscalibrate(c, "inertial.drag", 0.8);
       }},
      {"stiffening_cubic", "other_form",
       [](ConcealedCase& c) {
         HideExtra(
             c, "depth_dependent_resistance",
             ExtraTerm("k_z3", TermDirection::kNormal, {Feature::kDepth, Feature::kDepth, Feature::kDepth}, 2.5e5),
             "bearing resistance growing with the cube of depth, k z^3 (a form outside the discovery's library)");
         Miscalibrate(c, "inertial.drag", 1.2);
       }},
      {"friction_power_law", "other_form",
       [](ConcealedCase& c) {
         RomTerrainConfig& t = c.truth.terrain();
         t.friction.mode = "power";
         t.friction.mu_max = 0.9;
         t.friction.exponent = 1.5;
         HideFriction(c);
         c.hidden_formula = "mu(theta) = 0.9 cos(theta)^1.5 (0.73 at 30 deg, 0.32 at 60 deg)";
         c.truth_values["friction.mu_max"] = 0.9;
         c.truth_values["friction.exponent"] = 1.5;
         Miscalibrate(c, "spring.stiffness", 0.8);
       }},
      {"friction_linear_in_angle", "other_form",
       [](ConcealedCase& c) {
         HideFrictionCurve(
             c, [](double deg) { return 0.2 + 0.6 * (1.0 - deg / 90.0); },
             "mu(theta) = 0.2 + 0.6 (1 - theta / 90 deg), linear in the angle");
         Miscalibrate(c, "inertial.drag", 1.2);
       }},
      {"friction_step_in_angle", "other_form",
       [](ConcealedCase& c) {
         HideFrictionCurve(
             c, [](double deg) { return 0.35 + 0.3 / (1.0 + std::exp((deg - 45.0) / 5.0)); },
             "mu(theta) = 0.35 + 0.3 / (1 + exp((theta - 45 deg) / 5 deg)), a step between the "
             "shallow and the steep angles");
         Miscalibrate(c, "spring.stiffness", 0.8);
       }},
      // Permanent deformation in forms other than the model's stiff unloading branch.
      {"plastic_no_rebound", "other_form",
       [](ConcealedCase& c) {
         HideUnloadingLoss(
             c, "no_rebound", Feature::kDepth, 1.0,
             "a fully plastic bed: the spring's support is lost while the plate withdraws, -k z (v <= 0)");
         Miscalibrate(c, "inertial.drag", 1.2);
       }},
      {"plastic_crater_offset", "other_form",
       [](ConcealedCase& c) {
         HideUnloadingLoss(c, "crater_offset", Feature::kMaxDepth, 0.7,
                           "unloading along the loading slope from a crater 70 % as deep as the deepest point, "
                           "k (z - 0.7 z_max) (v <= 0)");
         Miscalibrate(c, "spring.stiffness", 1.2);
       }},
      // Physics the ROM has no law for: three families, two forms each.
      {"bulldozing_linear", "open_world",
       [](ConcealedCase& c) {
         HideExtra(c, "bulldozing",
                   ExtraTerm("pile", TermDirection::kTangential, {Feature::kDepth, Feature::kSignVSlip}, 1500.0),
                   "the grains piled ahead of the plate resist its slip in proportion to depth, k z sgn(u)");
         Miscalibrate(c, "spring.stiffness", 1.3);
       }},
      {"bulldozing_quadratic", "open_world",
       [](ConcealedCase& c) {
         HideExtra(c, "bulldozing",
                   ExtraTerm("pile2", TermDirection::kTangential,
                             {Feature::kDepth, Feature::kDepth, Feature::kSignVSlip}, 2.0e4),
                   "a pile ahead of the plate whose resistance grows with the square of depth, k z^2 sgn(u)");
         Miscalibrate(c, "inertial.drag", 0.8);
       }},
      {"slip_viscous", "open_world",
       [](ConcealedCase& c) {
         HideExtra(c, "rate_dependent_friction",
                   ExtraTerm("slip_c", TermDirection::kTangential, {Feature::kVSlip}, 60.0),
                   "a sliding resistance growing with the slip speed, c u");
         Miscalibrate(c, "spring.stiffness", 0.8);
       }},
      {"slip_quadratic", "open_world",
       [](ConcealedCase& c) {
         HideExtra(c, "rate_dependent_friction",
                   ExtraTerm("slip_b", TermDirection::kTangential, {Feature::kVSlip, Feature::kAbsVSlip}, 60.0),
                   "a sliding resistance growing with the square of the slip speed, b u |u|");
         Miscalibrate(c, "inertial.drag", 1.2);
       }},
      {"yield_threshold", "open_world",
       [](ConcealedCase& c) {
         HideExtra(c, "yield_threshold", ExtraTerm("yield", TermDirection::kNormal, {Feature::kSignVIn}, 40.0),
                   "a rate-independent bearing resistance once in the bed (a yield stress), F0 sgn(v)");
         Miscalibrate(c, "spring.stiffness", 1.2);
       }},
      {"yield_while_moving_in", "open_world",
       [](ConcealedCase& c) {
         HideExtra(c, "yield_threshold", ExtraTerm("yield_in", TermDirection::kNormal, {}, 50.0, true, false),
                   "a constant bearing resistance while the plate moves in, none while it withdraws, F0 (v > 0)");
         Miscalibrate(c, "inertial.drag", 0.8);
       }},
      // Recording faults.
      {"pose_delay", "measurement",
       [](ConcealedCase& c) {
         HidePoseDelay(c, 0.006, "the pose stream lags the command by 6 ms (a motion-capture latency)");
         Miscalibrate(c, "spring.stiffness", 1.2);
       }},
      {"depth_gain", "measurement",
       [](ConcealedCase& c) {
         c.expected_verdict = "measurement";
         c.fault_kind = "channel_scale";
         c.fault_value = 1.06;
         c.record.depth_gain = 1.06;
         c.concealment.push_back("the recorded depth reads 6 % high (a miscalibrated gain)");
         Miscalibrate(c, "inertial.drag", 0.8);
       }},
      // The paper's design, one trial per angle.
      {"friction_one_trial_per_angle", "design",
       [](ConcealedCase& c) {
         HideFrictionTable(c);
         c.trials = OnePerAngle();
         c.concealment.push_back("one trial per angle (90/60/30 deg at 500 N): no fold sees an angle it drops");
         Miscalibrate(c, "spring.stiffness", 1.3);
       }},
      {"consistent_one_trial_per_angle", "design",
       [](ConcealedCase& c) {
         c.expected_verdict = "consistent";
         c.trials = OnePerAngle();
       }},
      // Robot cases: hops of the robot of config/robot_rom.yaml on its own terrain (spring, plastic unloading, a light
      // damper, inertial drag, fixed mu 0.5) plus what each case says.
      {"robot_viscous_damping", "robot_named",
       [](ConcealedCase& c) {
         c.truth.terrain().damper.enabled = true;
         c.truth.terrain().damper.damping_Ns_per_m = 200.0;
         c.truth_values["damper.damping"] = 200.0;
         HideLaw(c, "viscous_damping");
         Miscalibrate(c, "robot.spring.stiffness", 1.2);
       },
       true},
      {"robot_velocity_squared_drag", "robot_named",
       [](ConcealedCase& c) {
         c.truth.terrain().inertial.enabled = true;
         c.truth.terrain().inertial.drag_Ns2_per_m2 = 300.0;
         c.truth_values["inertial.drag"] = 300.0;
         HideLaw(c, "velocity_squared_drag");
         Miscalibrate(c, "spring.stiffness", 0.7);
       },
       true},
      {"robot_added_mass", "robot_named", [](ConcealedCase& c) { HideRobotAddedMass(c); }, true},
      {"robot_plastic_deformation", "robot_named",
       [](ConcealedCase& c) {
         c.truth_values["plasticity.unloading_stiffness"] = c.truth.terrain().plasticity.unloading_stiffness_N_per_m;
         HideLaw(c, "plastic_deformation");
         Miscalibrate(c, "robot.spring.stored_energy", 0.85);
       },
       true},
      {"robot_angle_dependent_friction", "robot_named",
       [](ConcealedCase& c) {
         // mu(theta) = 0.8 cos(theta)^0.8 in the foot's intrusion angle: 0.7 at 30 deg, 0.46 at 60 deg, less
         // steeply than the model's fixed 0.5 can follow.
         RomTerrainConfig& t = c.truth.terrain();
         t.friction.mode = "power";
         t.friction.mu_max = 0.8;
         t.friction.exponent = 0.8;
         c.truth_values["friction.mu_max"] = 0.8;
         c.truth_values["friction.exponent"] = 0.8;
         c.hidden_formula = "mu(theta) = 0.8 cos(theta)^0.8 in the foot's intrusion angle";
         HideFriction(c);
       },
       true},
      // Robot-side physics: the truth's linkage loses energy in its joints, the model's is lossless.
      {"robot_linkage_damping", "robot_side",
       [](ConcealedCase& c) {
         HideRobotTerm(c, "robot.joint.damping", 0.05, "tau = -c dbeta/dt on the leg's opening, c = 0.05 N m s/rad");
         Miscalibrate(c, "spring.stiffness", 0.8);
       },
       true},
      {"robot_linkage_friction", "robot_side",
       [](ConcealedCase& c) {
         HideRobotTerm(c, "robot.joint.friction", 1.0,
                       "tau = -1 N m tanh(dbeta/dt / 0.2 rad/s) on the leg's opening (Coulomb friction)");
       },
       true},
      // An elastic rubber sole, compressed ~1 mm by the stance's peak force: it gives back what it stores while the
      // bed keeps its crater, and it spreads the bed's damping over the pad's compression. Hidden from a model whose
      // sole is rigid.
      {"robot_compliant_foot", "robot_side",
       [](ConcealedCase& c) {
         HideRobotTerm(c, "robot.foot.pad_compliance", 3e-6,
                       "an elastic pad between sole and bed, compressed by 3e-6 m/N x the foot's normal force");
         Miscalibrate(c, "spring.stiffness", 0.8);
       },
       true},
      // A spring that returns 75 % of what it stores. On releases alone it is a spring 0.75 as stiff wound with 0.75
      // of the energy: the hops cannot tell them apart, and the diagnosis must say so and name the hop that would.
      {"robot_spring_hysteresis_confounded", "robot_confounded",
       [](ConcealedCase& c) {
         HideRobotTerm(c, "robot.spring.hysteresis", 0.25,
                       "the spring pushes with 0.75 k (beta - beta_rest) while it relaxes, k while it is loaded");
         c.expected_verdict = "confounded";
         c.confounded_terms = {"parameters_only", "spring_hysteresis"};
         c.concealment.push_back("spring releases only: a release never loads the spring again");
       },
       true},
      // The same spring with two hops whose controller loaded the spring again in stance: they separate it.
      {"robot_spring_hysteresis", "robot_side",
       [](ConcealedCase& c) {
         HideRobotTerm(c, "robot.spring.hysteresis", 0.25,
                       "the spring pushes with 0.75 k (beta - beta_rest) while it relaxes, k while it is loaded");
         for (const TrialDesign& d : CommandedHops()) c.trials.push_back(d);
         c.concealment.push_back(
             "two of the eight hops pull the leg in during stance (a leg command of -300 N for "
             "10 ms, -400 N from 5 to 15 ms): /hopper/leg_command");
       },
       true},
      // Three hops at one kick-off angle: the design varies nothing, yet the bed's damping (on the foot's velocity)
      // and a linkage's (on the leg's opening) leave different traces in the stroke.
      {"robot_one_angle", "robot_design",
       [](ConcealedCase& c) {
         c.trials = {{60.0, 0.0, 0.0}, {60.0, 0.0, 0.0}, {60.0, 0.0, 0.0}};
         c.truth.terrain().damper.enabled = true;
         c.truth.terrain().damper.damping_Ns_per_m = 200.0;
         c.truth_values["damper.damping"] = 200.0;
         HideLaw(c, "viscous_damping");
         c.concealment.push_back("every hop at 60 deg: a design that varies nothing but the noise");
       },
       true},
      {"robot_parameters_only", "robot_null",
       [](ConcealedCase& c) {
         c.expected_verdict = "parameters_only";
         Miscalibrate(c, "robot.spring.stiffness", 1.3);
         Miscalibrate(c, "spring.stiffness", 0.6);
       },
       true},
      {"robot_consistent", "robot_null", [](ConcealedCase& c) { c.expected_verdict = "consistent"; }, true},
      // A recording fault, not physics: the motion capture's poses stamped 6 ms late against the kick-off.
      {"robot_pose_delay", "robot_measurement",
       [](ConcealedCase& c) {
         HidePoseDelay(c, 0.006, "the body's and the foot's poses lag the kick-off by 6 ms (a motion-capture latency)");
         Miscalibrate(c, "robot.spring.stiffness", 1.2);
       },
       true},
      // On config/robot_rom.yaml's bed (a 350 N/m spring) an elastic unloading would give back ~3 N: the body alone
      // cannot show it held out. A firmer bed (twenty times the spring, truth and model alike; at ten times the
      // recalibration's damping and drag absorb it within the held-out spread) gives back what the plastic branch
      // keeps.
      {"robot_plastic_body_only", "robot_body_only",
       [](ConcealedCase& c) {
         c.truth.terrain().spring.stiffness_N_per_m *= 20.0;
         c.truth_values["plasticity.unloading_stiffness"] = c.truth.terrain().plasticity.unloading_stiffness_N_per_m;
         HideLaw(c, "plastic_deformation");
         c.record.with_foot = false;
         c.concealment[0] =
             "only the body's pose is recorded (no foot pose, no foot force): the foot's sinkage and "
             "slip show only through the body";
         c.concealment.push_back("a firmer bed than config/robot_rom.yaml's: terrain spring 7000 N/m");
       },
       true},
      // A rover's own sensors instead of a foot tracker: the body's pose and an IMU on the body.
      {"robot_added_mass_imu", "robot_body_only",
       [](ConcealedCase& c) {
         HideRobotAddedMass(c);
         WithImu(c);
       },
       true},
      {"robot_linkage_damping_onboard", "robot_body_only",
       [](ConcealedCase& c) {
         HideRobotTerm(c, "robot.joint.damping", 0.05, "tau = -c dbeta/dt on the leg's opening, c = 0.05 N m s/rad");
         WithImu(c);
         c.record.with_joints = true;
         c.record.joint_sigma_rad = 1.5e-3;
         c.concealment[0] =
             "a rover's own sensors: the body's pose, an IMU (0.2 m/s^2, 0.01 rad/s) and the leg's joint encoders "
             "(/joint_states, 1.5 mrad), no foot pose or force";
       },
       true},
      {"robot_consistent_imu", "robot_body_only",
       [](ConcealedCase& c) {
         c.expected_verdict = "consistent";
         WithImu(c);
       },
       true},
      {"robot_added_mass_imu_only", "robot_imu_only",
       [](ConcealedCase& c) {
         HideRobotAddedMass(c);
         WithImuOnly(c);
       },
       true},
      {"robot_linkage_damping_imu_only", "robot_imu_only",
       [](ConcealedCase& c) {
         HideRobotTerm(c, "robot.joint.damping", 0.05, "tau = -c dbeta/dt on the leg's opening, c = 0.05 N m s/rad");
         WithImuOnly(c);
       },
       true},
      {"robot_consistent_imu_only", "robot_imu_only",
       [](ConcealedCase& c) {
         c.expected_verdict = "consistent";
         WithImuOnly(c);
       },
       true},
      {"robot_consistent_body_only", "robot_body_only",
       [](ConcealedCase& c) {
         c.expected_verdict = "consistent";
         c.record.with_foot = false;
         c.concealment[0] = "only the body's pose is recorded";
       },
       true},
  };
  return table;
}

}  // namespace

std::vector<std::string> ConcealedCaseNames() {
  std::vector<std::string> names;
  for (const CaseSpec& s : CaseTable()) {
    if (!s.robot) names.push_back(s.name);
  }
  return names;
}

std::vector<std::string> HopCaseNames() {
  std::vector<std::string> names;
  for (const CaseSpec& s : CaseTable()) {
    if (s.robot) names.push_back(s.name);
  }
  return names;
}

bool IsHopCase(const std::string& name) {
  for (const CaseSpec& s : CaseTable()) {
    if (name == s.name) return s.robot;
  }
  return false;
}

std::vector<std::string> ConcealedCaseNames(const std::string& group) {
  std::vector<std::string> names;
  for (const CaseSpec& s : CaseTable()) {
    if (group == s.group) names.push_back(s.name);
  }
  return names;
}

ConcealedCase MakeConcealedCase(const std::string& name, const Model& base) {
  if (base.backend() != "rom")
    throw core::InvalidArgument("concealed cases are built on a ROM scenario, not '" + base.backend() + "'");
  const auto& table = CaseTable();
  const auto spec = std::find_if(table.begin(), table.end(), [&](const CaseSpec& s) { return name == s.name; });
  if (spec == table.end()) {
    std::string known;
    for (const CaseSpec& s : table) known += (known.empty() ? "" : ", ") + std::string(s.name);
    throw core::InvalidArgument("unknown concealed case '" + name + "': expected one of " + known);
  }
  if (spec->robot != base.IsRobot()) {
    throw core::InvalidArgument("concealed case '" + name + "' is a " + (spec->robot ? "robot" : "plate") +
                                " case, built on a " + (spec->robot ? "robot" : "plate") + " scenario (config/" +
                                (spec->robot ? "robot_rom.yaml" : "plate_rom.yaml") + "); the base given is a " +
                                base.kind() + " scenario");
  }
  ConcealedCase c;
  c.name = name;
  c.group = spec->group;
  c.record.seed = 11;
  c.truth = base;
  if (spec->robot) {
    // The robot's truth is its config's terrain (with the damping and drag that keep the foot from bouncing off the
    // bed's spring) plus what each case says.
    c.trials = HopDesign();
    c.record.pre_samples = 100;          // the robot stood 0.1 s before its release
    c.record.pose_sigma_m = 1e-3;        // 1 mm and 0.1 deg: a motion-capture rig's noise on a robot moving ~0.5 m
    c.record.angle_sigma_rad = 1.75e-3;  // 0.1 deg
    c.concealment.push_back("no /hopper/foot_wrench: the bed's force shows only through the robot's motion");
    c.concealment.push_back("pose noise sigma 1 mm on x and z, 0.1 deg on pitch, body and foot");
  } else {
    // The plate's truth has no laws beyond what each case says: damper, inertial depth gain and added mass off
    // unless it is the term.
    RomTerrainConfig& t = c.truth.terrain();
    t.damper.enabled = false;
    t.added_mass.enabled = false;
    t.inertial.depth_gain_Ns2_per_m3 = 0.0;
    c.trials = StandardDesign();
    c.record.pose_sigma_m = 1e-3;  // 1 mm, a motion-capture rig's noise on a plate moving ~0.1 m
    c.concealment.push_back("no /plate/terrain_wrench: the bed's force shows only through the plate's motion");
    c.concealment.push_back("pose noise sigma 1 mm on x and z");
  }
  c.expected_verdict = "missing_physics";
  c.model = c.truth;
  c.without = c.truth;
  spec->build(c);
  return c;
}

namespace {

// What a rig's logger records before the drive when the case is delivered as a rig does [s].
constexpr double kLoggerRestS = 0.1;

RecordOptions TrialRecordOptions(const ConcealedCase& c, std::size_t k) {
  RecordOptions o = c.record;
  o.seed = c.record.seed + static_cast<unsigned>(k);
  o.offset_s = c.record.offset_s + 1000.0 + 37.25 * static_cast<double>(k);  // each trial on the rig's own clock
  // A rig's logger runs before the trial: the recording starts with the plate at rest (the robot stands already).
  if (!c.realism.empty())
    o.pre_samples = std::max(o.pre_samples, static_cast<int>(std::lround(kLoggerRestS / o.period_s)));
  return o;
}

RecordOptions NoiseFree(RecordOptions o) {
  o.pose_sigma_m = o.terrain_sigma_N = o.angle_sigma_rad = o.moment_sigma_Nm = 0.0;
  o.imu_accel_sigma_mps2 = o.imu_rate_sigma_radps = o.joint_sigma_rad = 0.0;
  return o;
}

// A recording as the case's rig delivers it: the ideal one, or its motion capture through the realism layers (which
// take the truth from the same trial recorded without noise).
template <typename Record>
auto Deliver(const ConcealedCase& c, const RecordOptions& o, const Record& record) {
  auto r = record(o);
  if (!c.realism.empty()) ApplyRealism(r, record(NoiseFree(o)), c.realism, o.seed * 7919u + 17u);
  return r;
}

}  // namespace

std::vector<PlateRecording> RecordCase(const ConcealedCase& c) {
  std::vector<PlateRecording> out;
  for (std::size_t k = 0; k < c.trials.size(); ++k) {
    const RecordOptions o = TrialRecordOptions(c, k);
    const TrialDesign& d = c.trials[k];
    const std::string source = c.name + "_" + std::to_string(k) + "_" + core::FormatShort(d.angle_deg) + "deg_" +
                               core::FormatShort(d.f_max_N) + "N.bag";
    out.push_back(
        Deliver(c, o, [&](const RecordOptions& with) { return SimulateRecording(c.truth.plate(), d, with, source); }));
  }
  return out;
}

std::vector<HopRecording> RecordHopCase(const ConcealedCase& c) {
  std::vector<HopRecording> out;
  for (std::size_t k = 0; k < c.trials.size(); ++k) {
    const std::string source =
        c.name + "_" + std::to_string(k) + "_" + core::FormatShort(c.trials[k].angle_deg) + "deg.bag";
    out.push_back(Deliver(c, TrialRecordOptions(c, k), [&](const RecordOptions& with) {
      return SimulateHopRecording(c.truth.robot(), c.trials[k], with, source);
    }));
  }
  return out;
}

std::map<std::string, double> EffectSize(const ConcealedCase& c) {
  // What the effect (or the recording fault) changes in the noise-free recordings.
  RecordOptions with = c.record;
  with.pose_sigma_m = 0.0;
  with.terrain_sigma_N = 0.0;
  with.angle_sigma_rad = 0.0;
  with.moment_sigma_Nm = 0.0;
  RecordOptions clean = with;
  clean.pose_delay_s = 0.0;
  clean.depth_gain = 1.0;
  if (c.truth.IsRobot()) {
    // On the common grid from each hop's release, up to the shorter of the two hops.
    std::vector<double> ss(3, 0.0);
    std::size_t n = 0;
    for (const TrialDesign& d : c.trials) {
      const auto a = AlignHops(SimulateHopRecording(c.truth.robot(), d, with, "with"), 1e-3).front().hop->body;
      const auto b = AlignHops(SimulateHopRecording(c.without.robot(), d, clean, "without"), 1e-3).front().hop->body;
      const std::size_t m = std::min(a.size(), b.size());
      for (std::size_t i = 0; i < m; ++i) {
        const Eigen::Vector3d e = a[i] - b[i] - (a[0] - b[0]).cwiseProduct(Eigen::Vector3d(1.0, 0.0, 0.0));
        for (int j = 0; j < 3; ++j) ss[j] += e[j] * e[j];
      }
      n += m;
    }
    return {{"body_x_m", std::sqrt(ss[0] / n)},
            {"body_z_m", std::sqrt(ss[1] / n)},
            {"body_pitch_rad", std::sqrt(ss[2] / n)}};
  }
  std::map<std::string, double> size{{"depth_m", 0.0}, {"slip_m", 0.0}};
  double sd = 0.0, ss = 0.0;
  std::size_t n = 0;
  for (const TrialDesign& d : c.trials) {
    const PlateRecording a = SimulateRecording(c.truth.plate(), d, with, "with");
    const PlateRecording b = SimulateRecording(c.without.plate(), d, clean, "without");
    const std::size_t m = std::min(a.position_m.size(), b.position_m.size());
    for (std::size_t i = 0; i < m; ++i) {
      const Eigen::Vector3d e = a.position_m.v[i] - b.position_m.v[i];
      sd += e.z() * e.z();
      ss += e.x() * e.x();
    }
    n += m;
  }
  size["depth_m"] = std::sqrt(sd / static_cast<double>(n));
  size["slip_m"] = std::sqrt(ss / static_cast<double>(n));
  return size;
}

std::string TruthSidecarYaml(const ConcealedCase& c) {
  YAML::Emitter e;
  e.SetDoublePrecision(10);
  e << YAML::BeginMap;
  e << YAML::Key << "case" << YAML::Value << c.name;
  e << YAML::Key << "expected_verdict" << YAML::Value << c.expected_verdict;
  e << YAML::Key << "group" << YAML::Value << c.group;
  e << YAML::Key << "hidden_term" << YAML::Value << c.hidden_term;
  e << YAML::Key << "expected_family" << YAML::Value << c.expected_family;
  e << YAML::Key << "hidden_formula" << YAML::Value << c.hidden_formula;
  if (!c.fault_kind.empty()) {
    e << YAML::Key << "fault" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "kind" << YAML::Value
      << c.fault_kind << YAML::Key << "value" << YAML::Value << c.fault_value << YAML::EndMap;
  }
  e << YAML::Key << "confounded_terms" << YAML::Value << YAML::Flow << c.confounded_terms;
  e << YAML::Key << "truth_values" << YAML::Value << YAML::BeginMap;
  for (const auto& [k, v] : c.truth_values) e << YAML::Key << k << YAML::Value << v;
  e << YAML::EndMap;
  e << YAML::Key << "model_values" << YAML::Value << YAML::BeginMap;
  for (const auto& [k, v] : c.model_values) e << YAML::Key << k << YAML::Value << v;
  e << YAML::EndMap;
  e << YAML::Key << "effect_rms" << YAML::Value << YAML::BeginMap;
  for (const auto& [k, v] : EffectSize(c)) e << YAML::Key << k << YAML::Value << v;
  e << YAML::EndMap;
  e << YAML::Key << "pose_sigma_m" << YAML::Value << c.record.pose_sigma_m;
  std::vector<std::string> layers;
  for (Realism l : c.realism) layers.push_back(RealismName(l));
  e << YAML::Key << "realism" << YAML::Value << YAML::Flow << layers;
  e << YAML::Key << "concealment" << YAML::Value << c.concealment;
  e << YAML::Key << "trials" << YAML::Value << YAML::BeginSeq;
  for (const TrialDesign& d : c.trials) {
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "angle_deg" << YAML::Value << d.angle_deg << YAML::Key
      << "f_max_N" << YAML::Value << d.f_max_N << YAML::Key << "t_end_s" << YAML::Value << d.t_end_s;
    if (d.has_command()) {
      e << YAML::Key << "command_N" << YAML::Value << d.command_N << YAML::Key << "command_start_s" << YAML::Value
        << d.command_start_s << YAML::Key << "command_end_s" << YAML::Value << d.command_end_s;
    }
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

void WriteCaseFiles(const std::string& dir, const ConcealedCase& c) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create '" + dir + "': " + ec.message());
  YAML::Emitter model;
  model << c.model.ToYaml();
  WriteTextFile(dir + "/model.yaml",
                "# the model the diagnosis is given (case " + c.name + ")\n" + std::string(model.c_str()) + "\n");
  WriteTextFile(dir + "/truth.yaml", "# ground truth: the diagnosis never reads this file\n" + TruthSidecarYaml(c));
}

}  // namespace granular_hopper::diagnosis
