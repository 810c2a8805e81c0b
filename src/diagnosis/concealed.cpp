#include "granular_hopper/diagnosis/concealed.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <stdexcept>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/diagnosis/recalibrate.h"
#include "granular_hopper/diagnosis/report.h"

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
  for (int i = -o.pre_samples; i < 0; ++i) {
    stamp(o.offset_s + i * o.period_s);
    r.command_N.v.push_back(Eigen::Vector3d::Zero());
    r.position_m.v.push_back(Eigen::Vector3d::Zero());
    if (r.terrain_N) r.terrain_N->v.push_back(Eigen::Vector3d::Zero());
  }
  const auto every = std::max<std::int64_t>(1, std::llround(o.period_s / trial.TimeStep()));
  while (true) {
    const core::PlateState& s = trial.State();
    stamp(o.offset_s + s.t_s);
    r.command_N.v.push_back(s.drive_force_N * profile.Axis_W());
    // Drawn in this order on every sample, whether or not a sigma is zero, so a recording's noise does not depend
    // on which other noise is switched on.
    const double px = unit(rng), pz = unit(rng), fx = unit(rng), fz = unit(rng);
    r.position_m.v.push_back(s.p_WPo_m + o.pose_sigma_m * Eigen::Vector3d(px, 0.0, pz));
    if (r.terrain_N) r.terrain_N->v.push_back(s.F_Po_W_N + o.terrain_sigma_N * Eigen::Vector3d(fx, 0.0, fz));
    if (trial.Done()) break;
    trial.StepUntil(trial.StepIndex() + every);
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

void Miscalibrate(ConcealedCase& c, const std::string& name, double factor) {
  const double v = GetRomParameter(c.truth, name);
  SetRomParameter(c.model, name, v * factor);
  c.truth_values[name] = v;
  c.model_values[name] = v * factor;
  c.concealment.push_back(name + " miscalibrated at the same time: the model has " + core::FormatShort(v * factor) +
                          " where the truth has " + core::FormatShort(v));
}

// The truth with the hidden term taken out (what the model would be if only that were missing).
PlateScenario WithoutHidden(const ConcealedCase& c) {
  PlateScenario sc = c.truth;
  RomTerrainConfig& t = sc.terrain;
  if (const rom::RomLawSpec* law = rom::LawOfTerm(c.hidden_term)) law->enabled(t) = false;
  if (c.hidden_term == "angle_dependent_friction") {
    t.friction.mode = "fixed";
    t.friction.mu = c.model.terrain.friction.mu;
  }
  return sc;
}

}  // namespace

std::vector<std::string> ConcealedCaseNames() {
  return {"viscous_damping",
          "velocity_squared_drag",
          "added_mass",
          "plastic_deformation",
          "depth_dependent_resistance",
          "angle_dependent_friction",
          "parameters_only",
          "consistent",
          "confounded"};
}

ConcealedCase MakeConcealedCase(const std::string& name, const PlateScenario& base) {
  if (base.backend != "rom")
    throw core::InvalidArgument("concealed cases are built on a ROM scenario, not '" + base.backend + "'");
  ConcealedCase c;
  c.name = name;
  c.trials = StandardDesign();
  c.record.pose_sigma_m = 1e-3;  // 1 mm, a motion-capture rig's noise on a plate moving ~0.1 m
  c.record.seed = 11;
  c.truth = base;
  // The truth has no laws beyond what each case says: damper, inertial and added mass off unless it is the term.
  RomTerrainConfig& t = c.truth.terrain;
  t.damper.enabled = false;
  t.added_mass.enabled = false;
  t.inertial.depth_gain_Ns2_per_m3 = 0.0;
  c.concealment.push_back("no /plate/terrain_wrench: the bed's force shows only through the plate's motion");
  c.concealment.push_back("pose noise sigma 1 mm on x and z");
  c.expected_verdict = "missing_physics";
  c.hidden_term = name;
  auto hide = [&](auto disable) {
    c.model = c.truth;
    disable(c.model.terrain);
  };
  if (name == "viscous_damping") {
    t.damper.enabled = true;
    t.damper.damping_Ns_per_m = 25.0;
    hide([](RomTerrainConfig& m) { m.damper.enabled = false; });
    c.truth_values["damper.damping"] = 25.0;
    Miscalibrate(c, "spring.stiffness", 1.5);
  } else if (name == "velocity_squared_drag") {
    // The model's rate dependence is a linear damper, which absorbs much of the truth's quadratic drag.
    t.inertial.enabled = true;
    t.inertial.drag_Ns2_per_m2 = 300.0;
    hide([](RomTerrainConfig& m) {
      m.inertial.enabled = false;
      m.damper.enabled = true;
      m.damper.damping_Ns_per_m = 150.0;
    });
    c.truth_values["inertial.drag"] = 300.0;
    c.concealment.push_back(
        "the model has a linear damper (150 N s/m) in place of the drag: recalibrated, it "
        "takes up most of the rate dependence");
    Miscalibrate(c, "spring.stiffness", 0.7);
  } else if (name == "added_mass") {
    t.added_mass.enabled = true;
    t.added_mass.mass_per_depth_kg_per_m = 8.0;
    hide([](RomTerrainConfig& m) { m.added_mass.enabled = false; });
    c.truth_values["added_mass.mass_per_depth"] = 8.0;
    // Noise above the effect: the co-moving mass moves depth and slip by 1.2 and 1.7 mm RMS, the noise is 2 mm.
    c.record.pose_sigma_m = 2e-3;
    c.concealment[1] = "pose noise sigma 2 mm on x and z: more than the effect's RMS in either channel";
    Miscalibrate(c, "inertial.drag", 0.7);
  } else if (name == "plastic_deformation") {
    // Unloading 500x stiffer than loading: 1 to 2 mm of elastic rebound at these loads, about the noise.
    t.plasticity.enabled = true;
    t.plasticity.unloading_stiffness_N_per_m = 2.0e5;
    hide([](RomTerrainConfig& m) { m.plasticity.enabled = false; });
    c.truth_values["plasticity.unloading_stiffness"] = t.plasticity.unloading_stiffness_N_per_m;
    Miscalibrate(c, "inertial.drag", 1.4);
  } else if (name == "depth_dependent_resistance") {
    // The plastic branch needs the spring, so this truth has the spring alone, without plasticity.
    t.plasticity.enabled = false;
    t.spring.stiffness_N_per_m = 1500.0;
    hide([](RomTerrainConfig& m) { m.spring.enabled = false; });
    c.truth_values["spring.stiffness"] = 1500.0;
    Miscalibrate(c, "inertial.drag", 0.7);
  } else if (name == "angle_dependent_friction") {
    // mu above the model's fixed value at 30 deg and below it at 60 deg: their mean is the model's 0.5.
    t.friction.enabled = true;
    t.friction.mode = "table";
    t.friction.table_angle_deg = {30.0, 60.0};
    t.friction.table_mu = {0.62, 0.38};
    hide([&](RomTerrainConfig& m) {
      m.friction.mode = "fixed";
      m.friction.mu = 0.5;
    });
    c.truth_values["friction.mu@30"] = 0.62;
    c.truth_values["friction.mu@60"] = 0.38;
    c.model_values["friction.mu"] = 0.5;
    c.concealment.push_back(
        "the effect's sign varies across trials: mu is 0.12 above the model's fixed 0.5 at 30 deg "
        "and 0.12 below it at 60 deg, so a fixed mu fits their mean");
    Miscalibrate(c, "spring.stiffness", 1.3);
  } else if (name == "parameters_only") {
    c.hidden_term.clear();
    c.expected_verdict = "parameters_only";
    c.model = c.truth;
    Miscalibrate(c, "spring.stiffness", 1.6);
    Miscalibrate(c, "inertial.drag", 0.6);
  } else if (name == "consistent") {
    c.hidden_term.clear();
    c.expected_verdict = "consistent";
    c.model = c.truth;
  } else if (name == "confounded") {
    // A quadratic drag, seen in one short, moderate drive: the co-moving grains of an added mass hand over momentum
    // at the same rate, k v^2, and their inertia shows only under accelerations this trial does not reach. The model
    // has neither law.
    t.inertial.enabled = true;
    t.inertial.drag_Ns2_per_m2 = 300.0;
    c.truth_values["inertial.drag"] = 300.0;
    c.model = c.truth;
    c.model.terrain.inertial.enabled = false;
    c.hidden_term = "velocity_squared_drag";
    c.expected_verdict = "confounded";
    c.confounded_terms = {"velocity_squared_drag", "added_mass"};
    c.trials = {{90.0, 500.0, 0.05}};
    c.concealment.push_back("a single trial: one 0.05 s drive of 500 N at 90 deg");
  } else {
    std::string known;
    for (const std::string& n : ConcealedCaseNames()) known += (known.empty() ? "" : ", ") + n;
    throw core::InvalidArgument("unknown concealed case '" + name + "': expected one of " + known);
  }
  return c;
}

std::vector<PlateRecording> RecordCase(const ConcealedCase& c) {
  std::vector<PlateRecording> out;
  for (std::size_t k = 0; k < c.trials.size(); ++k) {
    RecordOptions o = c.record;
    o.seed = c.record.seed + static_cast<unsigned>(k);
    o.offset_s = c.record.offset_s + 1000.0 + 37.25 * static_cast<double>(k);  // each trial on the rig's own clock
    const TrialDesign& d = c.trials[k];
    const std::string source = c.name + "_" + std::to_string(k) + "_" + core::FormatShort(d.angle_deg) + "deg_" +
                               core::FormatShort(d.f_max_N) + "N.bag";
    out.push_back(SimulateRecording(c.truth, d, o, source));
  }
  return out;
}

std::map<std::string, double> EffectSize(const ConcealedCase& c) {
  std::map<std::string, double> size{{"depth_m", 0.0}, {"slip_m", 0.0}};
  if (c.hidden_term.empty()) return size;
  const PlateScenario without = WithoutHidden(c);
  RecordOptions clean = c.record;
  clean.pose_sigma_m = 0.0;
  clean.terrain_sigma_N = 0.0;
  double sd = 0.0, ss = 0.0;
  std::size_t n = 0;
  for (const TrialDesign& d : c.trials) {
    const PlateRecording a = SimulateRecording(c.truth, d, clean, "with");
    const PlateRecording b = SimulateRecording(without, d, clean, "without");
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
  e << YAML::Key << "hidden_term" << YAML::Value << c.hidden_term;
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
  e << YAML::Key << "concealment" << YAML::Value << c.concealment;
  e << YAML::Key << "trials" << YAML::Value << YAML::BeginSeq;
  for (const TrialDesign& d : c.trials) {
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "angle_deg" << YAML::Value << d.angle_deg << YAML::Key
      << "f_max_N" << YAML::Value << d.f_max_N << YAML::Key << "t_end_s" << YAML::Value << d.t_end_s << YAML::EndMap;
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
  model << ToYaml(c.model);
  WriteTextFile(dir + "/model.yaml",
                "# the model the diagnosis is given (case " + c.name + ")\n" + std::string(model.c_str()) + "\n");
  WriteTextFile(dir + "/truth.yaml", "# ground truth: the diagnosis never reads this file\n" + TruthSidecarYaml(c));
}

}  // namespace granular_hopper::diagnosis
