// The ROM's law table and its generic extra terms: one table drives reading, writing, validation and fitting, and an
// extra term that restates a named law reproduces it exactly, on the plate and on the robot's foot.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "../test_util.h"
#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/core/yaml_reader.h"
#include "granular_hopper/diagnosis/candidates.h"
#include "granular_hopper/plate_scenario.h"
#include "granular_hopper/robot/hop.h"
#include "granular_hopper/robot_scenario.h"

namespace granular_hopper {
namespace {

using core::ConfigError;
using core::ParseYaml;
using gh_test::ErrorOf;

const std::string kSource = GRANULAR_HOPPER_SOURCE_DIR;

std::string MessageOf(const std::string& yaml) {
  return ErrorOf([&] { LoadPlateScenario(ParseYaml(yaml, "test"), "'test.yaml'"); });
}

TEST(RomLawTable, EveryParameterIsReadWrittenAndFittedUnderItsOwnName) {
  std::set<std::string> names;
  for (const rom::RomLawSpec& law : rom::RomLawTable()) {
    for (const rom::RomParameterSpec& p : law.parameters) {
      const std::string name = rom::ParameterName(law, p);
      EXPECT_TRUE(names.insert(name).second) << name << " twice";
      EXPECT_TRUE(std::isfinite(p.range.hi)) << name << ": every range has a finite upper end";
      // A value inside the range, written and read back, and set and got through the fit's names.
      PlateScenario sc;
      const double v =
          std::min(0.5 * p.range.hi, rom::ValueOf(p, sc.terrain) > 0.0 ? 1.5 * rom::ValueOf(p, sc.terrain) : 1.2345);
      p.slot(sc.terrain) = v;
      const PlateScenario back = LoadPlateScenario(ToYaml(sc), "round trip");
      EXPECT_EQ(rom::ValueOf(p, back.terrain), v) << name;
      diagnosis::Model m(sc);
      diagnosis::SetRomParameter(m, name, 0.75 * v);
      EXPECT_EQ(diagnosis::GetRomParameter(m, name), 0.75 * v) << name;
      // Above its range, the reader names the key and the range.
      const std::string e = MessageOf("terrain: {" + std::string(law.key) + ": {" + p.key + ": 1e30}}");
      EXPECT_NE(e.find("config 'terrain." + name + "' = 1e+30"), std::string::npos) << e;
      EXPECT_NE(e.find("expected " + p.range.ToString()), std::string::npos) << e;
    }
    // Its switch round-trips too.
    PlateScenario sc;
    law.enabled(sc.terrain) = !rom::IsEnabled(law, sc.terrain);
    if (*law.requires) rom::FindLaw(law.requires)->enabled(sc.terrain) = true;
    for (const rom::RomLawSpec& other : rom::RomLawTable()) {
      if (!rom::IsEnabled(law, sc.terrain) && other.requires == std::string(law.key)) other.enabled(sc.terrain) = false;
    }
    const PlateScenario back = LoadPlateScenario(ToYaml(sc), "round trip");
    EXPECT_EQ(rom::IsEnabled(law, back.terrain), rom::IsEnabled(law, sc.terrain)) << law.key;
  }
  EXPECT_EQ(names.count("spring.stiffness"), 1u);
  EXPECT_EQ(names.count("friction.mu"), 1u);
}

TEST(RomLawTable, EveryTermOfTheVocabularyIsACandidateWhenItsLawIsOff) {
  PlateScenario sc;
  for (const rom::RomLawSpec& law : rom::RomLawTable()) {
    if (*law.term != '\0') law.enabled(sc.terrain) = false;
  }
  sc.terrain.spring.enabled = true;  // the plastic branch needs it
  for (const rom::RomLawSpec& law : rom::RomLawTable()) {
    if (*law.term == '\0' || law.key == std::string("spring")) continue;
    const auto terms = diagnosis::MissingTerms(sc, {});
    const auto it = std::find_if(terms.begin(), terms.end(), [&](const auto& t) { return t.term == law.term; });
    ASSERT_NE(it, terms.end()) << law.term;
    const diagnosis::Model with = diagnosis::WithTerm(sc, *it);
    EXPECT_TRUE(rom::IsEnabled(law, with.terrain())) << law.term;
    for (const std::string& p : it->params) EXPECT_GT(diagnosis::GetRomParameter(with, p), 0.0) << p;
  }
}

TEST(RomLawTable, SegmentsShareTheForceLawsAndKeepTheFriction) {
  RomTerrainConfig c;
  c.extra_terms.push_back(rom::ExtraTerm("n", rom::TermDirection::kNormal, {rom::Feature::kDepth}, 40.0));
  c.extra_terms.push_back(rom::ExtraTerm("t", rom::TermDirection::kTangential, {rom::Feature::kVSlip}, 8.0));
  const RomTerrainConfig s = rom::ShareAmong(c, 4);
  EXPECT_DOUBLE_EQ(s.spring.stiffness_N_per_m, c.spring.stiffness_N_per_m / 4);
  EXPECT_DOUBLE_EQ(s.inertial.depth_gain_Ns2_per_m3, c.inertial.depth_gain_Ns2_per_m3 / 4);
  EXPECT_EQ(s.friction.mu, c.friction.mu);
  EXPECT_DOUBLE_EQ(s.extra_terms[0].coefficient(), 10.0);
  EXPECT_EQ(s.extra_terms[1].coefficient(), 8.0);
}

TEST(ExtraTerms, RoundTripThroughYamlAndRefuseBadEntriesByKey) {
  const std::string yaml =
      "terrain:\n  extra_terms:\n"
      "    - {name: rate_hardening, direction: normal, features: [v_in, abs_v_in, depth], coefficient: 1500,"
      " phases: [moving_in]}\n"
      "    - {name: side_drag, direction: tangential, features: [v_slip], coefficient: -2.5}\n";
  const PlateScenario sc = LoadPlateScenario(ParseYaml(yaml, "test"), "test");
  ASSERT_EQ(sc.terrain.extra_terms.size(), 2u);
  const rom::ExtraTerm& a = sc.terrain.extra_terms[0];
  EXPECT_EQ(a.name(), "rate_hardening");
  EXPECT_EQ(a.features().size(), 3u);
  EXPECT_TRUE(a.acts_moving_in());
  EXPECT_FALSE(a.acts_moving_out());
  EXPECT_EQ(a.Formula(), "F_n = 1500 N/(m/s)/(m/s)/(m) * v * |v| * z (moving in)");
  EXPECT_EQ(sc.terrain.extra_terms[1].coefficient(), -2.5);
  const std::string text = core::EmitYaml(ToYaml(sc));
  const PlateScenario back = LoadPlateScenario(ParseYaml(text, "round trip"), "round trip");
  EXPECT_EQ(core::EmitYaml(ToYaml(back)), text);
  EXPECT_EQ(diagnosis::GetRomParameter(back, "extra_terms.side_drag"), 2.5);
  EXPECT_NE(std::find(diagnosis::FittableRomParameters(back).begin(), diagnosis::FittableRomParameters(back).end(),
                      "extra_terms.rate_hardening"),
            diagnosis::FittableRomParameters(back).end());

  auto one = [](const std::string& entry) { return "terrain: {extra_terms: [" + entry + "]}"; };
  std::string e = MessageOf(one("{name: x, features: [speed], coefficient: 1}"));
  EXPECT_NE(e.find("'terrain.extra_terms[0].features[0]' is 'speed'; expected one of: depth, max_depth"),
            std::string::npos)
      << e;
  e = MessageOf(one("{name: x, coefficient: .nan}"));
  EXPECT_NE(e.find("terrain.extra_terms[0].coefficient"), std::string::npos) << e;
  e = MessageOf(one("{name: Bad-Name, coefficient: 1}"));
  EXPECT_NE(e.find("config 'terrain.extra_terms[0]': extra term name 'Bad-Name' is not valid"), std::string::npos) << e;
  e = MessageOf(one("{name: x, features: [accel_in, accel_in], coefficient: 1}"));
  EXPECT_NE(e.find("accel_in more than once"), std::string::npos) << e;
  e = MessageOf(one("{name: x, coefficient: 1, phases: []}"));
  EXPECT_NE(e.find("acts in no phase"), std::string::npos) << e;
  e = MessageOf(one("{name: x, coefficient: 1, direction: sideways}"));
  EXPECT_NE(e.find("expected one of: normal, tangential"), std::string::npos) << e;
  e = MessageOf(one("{name: x, coefficient: 1, sign: 2}"));
  EXPECT_NE(e.find("'terrain.extra_terms[0].sign' is not a known key"), std::string::npos) << e;
  e = MessageOf(one("{name: x, coefficient: 1}, {name: x, coefficient: 2}"));
  EXPECT_NE(e.find("'terrain.extra_terms[1].name' is 'x', the name of an earlier extra term"), std::string::npos) << e;
  e = MessageOf("terrain: {extra_terms: {name: x}}");
  EXPECT_NE(e.find("expected a list of mappings"), std::string::npos) << e;
}

// The plate's trajectory and bed force under a half-sine drive, sample by sample.
std::vector<core::PlateState> RunKick(const PlateScenario& sc, double angle_deg) {
  auto backend = MakePlateBackend(sc);
  core::PlateTrial trial(*backend, core::KickoffProfile::HalfSine(500.0, 0.1, core::DegToRad(angle_deg)), 0.05);
  std::vector<core::PlateState> out;
  while (!trial.Done()) {
    trial.Step();
    out.push_back(trial.State());
  }
  return out;
}

TEST(ExtraTerms, ADepthTermIsTheDepthSpring) {
  PlateScenario spring;
  spring.terrain.plasticity.enabled = false;
  PlateScenario extra = spring;
  extra.terrain.spring.enabled = false;
  extra.terrain.extra_terms.push_back(rom::ExtraTerm("k_z", rom::TermDirection::kNormal, {rom::Feature::kDepth},
                                                     spring.terrain.spring.stiffness_N_per_m));
  for (double angle : {90.0, 40.0}) {
    const auto a = RunKick(spring, angle), b = RunKick(extra, angle);
    ASSERT_EQ(a.size(), b.size());
    double worst_x = 0.0, worst_f = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      worst_x = std::max(worst_x, (a[i].p_WPo_m - b[i].p_WPo_m).norm());
      worst_f = std::max(worst_f, (a[i].F_Po_W_N - b[i].F_Po_W_N).norm());
    }
    // The term enters the normal force's sum in another order than the spring: rounding only.
    EXPECT_LT(worst_x, 1e-12) << angle << " deg";
    EXPECT_LT(worst_f, 1e-9) << angle << " deg";
  }
}

TEST(ExtraTerms, AnInertialTermAndAFluxTermAreTheAddedMassLaw) {
  // m_a = k z moving with the plate, and the momentum k v^2 of the grains joining it while it moves in.
  PlateScenario law;
  law.terrain.added_mass.enabled = true;
  law.terrain.added_mass.mass_per_depth_kg_per_m = 8.0;
  PlateScenario extra = law;
  extra.terrain.added_mass.enabled = false;
  using rom::Feature;
  extra.terrain.extra_terms.push_back(
      rom::ExtraTerm("co_moving", rom::TermDirection::kNormal, {Feature::kAccelIn, Feature::kDepth}, 8.0));
  extra.terrain.extra_terms.push_back(
      rom::ExtraTerm("joining", rom::TermDirection::kNormal, {Feature::kVIn, Feature::kAbsVIn}, 8.0, true, false));
  for (double angle : {90.0}) {
    const auto a = RunKick(law, angle), b = RunKick(extra, angle);
    ASSERT_EQ(a.size(), b.size());
    double worst_x = 0.0, worst_f = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      worst_x = std::max(worst_x, (a[i].p_WPo_m - b[i].p_WPo_m).norm());
      worst_f = std::max(worst_f, (a[i].F_Po_W_N - b[i].F_Po_W_N).norm());
    }
    std::printf(
        "[ measure  ] added mass as extra terms at %.0f deg: largest position difference %.2e m, force %.2e N\n", angle,
        worst_x, worst_f);
    // The law's reaction is summed in another order: rounding only.
    EXPECT_LT(worst_x, 1e-9);
    EXPECT_LT(worst_f, 1e-6);
  }
}

TEST(ExtraTerms, ATangentialTermIsAHorizontalForceBesideFriction) {
  PlateScenario sc;
  sc.terrain.friction.enabled = false;
  const double c = 40.0;  // N s/m
  sc.terrain.extra_terms.push_back(
      rom::ExtraTerm("slip_drag", rom::TermDirection::kTangential, {rom::Feature::kVSlip}, c));
  auto backend = MakePlateBackend(sc);
  backend->Reset(core::DegToRad(30.0));
  int checked = 0;
  for (int i = 0; i < 5000; ++i) {
    const core::PlateState before = backend->State();
    backend->Step(300.0);
    const core::PlateState& s = backend->State();
    // The only horizontal force of the bed is the term's, at the state the step started from.
    if (s.depth_m() > 0.0 && before.depth_m() > 0.0) {
      ASSERT_NEAR(s.F_Po_W_N.x(), -c * before.v_WPo_mps.x(), 1e-9 * c) << "step " << i;
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(ExtraTerms, APhaseGateSwitchesTheTermOff) {
  const rom::ExtraTerm in("in_only", rom::TermDirection::kNormal, {rom::Feature::kVIn}, 10.0, true, false);
  rom::ContactState s;
  s.v_in_mps = 0.5;
  EXPECT_DOUBLE_EQ(in.Evaluate(s), 5.0);
  s.v_in_mps = -0.5;
  EXPECT_EQ(in.Evaluate(s), 0.0);
  s.v_in_mps = 0.0;
  EXPECT_EQ(in.Evaluate(s), 0.0) << "at rest is not moving in";
}

TEST(ExtraTerms, ANegativeInertialMassIsRefusedWithTheStepNamed) {
  PlateScenario sc;
  sc.terrain.extra_terms.push_back(
      rom::ExtraTerm("anti_mass", rom::TermDirection::kNormal, {rom::Feature::kAccelIn, rom::Feature::kDepth}, -1e3));
  const std::string e = ErrorOf([&] { RunKick(sc, 90.0); });
  EXPECT_NE(e.find("effective mass"), std::string::npos) << e;
  EXPECT_NE(e.find("a negative added mass cannot be integrated"), std::string::npos) << e;
}

TEST(ExtraTerms, TheRobotsFootFeelsThem) {
  RobotScenario sc = LoadRobotScenarioFile(kSource + "/config/robot_rom.yaml");
  auto hop = [](const RobotScenario& s) {
    robot::HopperDynamics d(MakeHopperParams(s));
    return robot::SimulateHop(d, s.kick_angle_rad, robot::LegDrive::kSpring, std::nullopt, s.hop);
  };
  const robot::HopResult base = hop(sc);
  RobotScenario firmer = sc;
  firmer.terrain.extra_terms.push_back(rom::ExtraTerm("rate_hardening", rom::TermDirection::kNormal,
                                                      {rom::Feature::kVIn, rom::Feature::kAbsVIn}, 2000.0));
  const robot::HopResult f = hop(firmer);
  RobotScenario held = sc;
  held.terrain.extra_terms.push_back(
      rom::ExtraTerm("slip_drag", rom::TermDirection::kTangential, {rom::Feature::kVSlip}, 200.0));
  const robot::HopResult h = hop(held);
  std::printf(
      "[ measure  ] robot: sinkage %.2f -> %.2f mm with a v^2 normal term; slip %.2f -> %.2f mm with a "
      "slip drag\n",
      base.sinkage_m * 1e3, f.sinkage_m * 1e3, base.slip_m * 1e3, h.slip_m * 1e3);
  EXPECT_LT(f.sinkage_m, base.sinkage_m);
  EXPECT_LT(std::abs(h.slip_m), std::abs(base.slip_m));

  const std::string yaml =
      "terrain: {extra_terms: [{name: co_moving, direction: tangential, features: [accel_in], coefficient: 1}]}";
  YAML::Node root = core::LoadYamlFile(kSource + "/config/robot_rom.yaml");
  root["terrain"]["extra_terms"] = ParseYaml(yaml, "t")["terrain"]["extra_terms"];
  const std::string e = ErrorOf([&] { LoadRobotScenario(root, "'robot.yaml'", kSource + "/config"); });
  EXPECT_NE(e.find("terrain.extra_terms[0]"), std::string::npos) << e;
  EXPECT_NE(e.find("inertial terms only in the normal direction"), std::string::npos) << e;
}

// Grains moving with the sole (a normal term in accel_in) enter the robot's mass matrix. The vertical momentum
// balance over the stance, sum (N - M g) dt = M dv_com, holds only if the foot force reported includes their
// force, -m a_z, solved with the acceleration.
TEST(ExtraTerms, CoMovingGrainsUnderTheFootKeepTheMomentumBalance) {
  RobotScenario sc = LoadRobotScenarioFile(kSource + "/config/robot_rom.yaml");
  auto stance = [&](const RobotScenario& s, double* impulse_error, double* sinkage) {
    robot::HopperDynamics d(MakeHopperParams(s));
    d.Stand(s.kick_angle_rad - M_PI / 2);
    d.Release(robot::LegDrive::kSpring);
    const double m = d.TotalMass(), v0 = d.Kinematics().v_W_com.y();
    double impulse = 0.0, deepest = 0.0, worst = 0.0, scale = 0.0;
    for (int i = 0; i < static_cast<int>(0.05 / d.dt_s()); ++i) {
      d.Step();
      impulse += (d.contact().n_N - m * s.gravity_mps2) * d.dt_s();
      deepest = std::max(deepest, d.contact().max_depth_m);
      const double p = m * (d.Kinematics().v_W_com.y() - v0);
      worst = std::max(worst, std::abs(impulse - p));
      scale = std::max(scale, std::abs(p));
    }
    *impulse_error = worst / scale;
    *sinkage = deepest;
  };
  double e0 = 0.0, e1 = 0.0, z0 = 0.0, z1 = 0.0;
  stance(sc, &e0, &z0);
  RobotScenario heavy = sc;
  heavy.terrain.extra_terms.push_back(
      rom::ExtraTerm("co_moving", rom::TermDirection::kNormal, {rom::Feature::kAccelIn, rom::Feature::kDepth}, 20.0));
  stance(heavy, &e1, &z1);
  std::printf(
      "[ measure  ] robot stance, 50 ms: impulse balance error %.2e (no term), %.2e (co-moving mass 20 kg/m x "
      "depth); sinkage %.2f -> %.2f mm\n",
      e0, e1, z0 * 1e3, z1 * 1e3);
  EXPECT_LT(e0, 0.01);
  EXPECT_LT(e1, 0.01);
  EXPECT_NE(z1, z0);

  RobotScenario anti = sc;
  anti.terrain.extra_terms.push_back(
      rom::ExtraTerm("anti_mass", rom::TermDirection::kNormal, {rom::Feature::kAccelIn}, -1e3));
  const std::string e = ErrorOf([&] { stance(anti, &e1, &z1); });
  EXPECT_NE(e.find("a negative added mass cannot be integrated"), std::string::npos) << e;
}

}  // namespace
}  // namespace granular_hopper
