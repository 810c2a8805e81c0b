#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/plate_scenario.h"

namespace granular_hopper::core {
namespace {

struct TrialRun {
  std::vector<double> s, v, n;
  HopMetrics final;
  std::set<HopPhase> phases;
};

TrialRun RunPaperTrial(double angle_deg, const std::string& friction_mode = "fixed") {
  PlateScenario sc;
  sc.terrain.friction.mode = friction_mode;
  auto backend = MakePlateBackend(sc);
  PlateTrial trial(*backend, PaperProfile(DegToRad(angle_deg)), sc.simulation.post_drive_s);
  TrialRun r;
  while (!trial.Done()) {
    trial.Step();
    r.s.push_back(trial.State().s_axis_m);
    r.v.push_back(trial.State().v_axis_mps);
    r.n.push_back(trial.State().n_bottom_N);
    r.phases.insert(trial.Metrics().phase);
  }
  r.final = trial.Metrics();
  return r;
}

TEST(PlateTrial, SameProfileAndConfigGiveBitIdenticalStates) {
  const TrialRun a = RunPaperTrial(60.0);
  const TrialRun b = RunPaperTrial(60.0);
  EXPECT_EQ(a.s, b.s);
  EXPECT_EQ(a.v, b.v);
  EXPECT_EQ(a.n, b.n);
}

TEST(PlateTrial, LastsTheDrivePlusTheObservationWindow) {
  PlateScenario sc;
  auto backend = MakePlateBackend(sc);
  PlateTrial trial(*backend, PaperProfile(DegToRad(90.0)), 0.05);
  EXPECT_EQ(trial.TotalSteps(), 15000);
  trial.StepUntil(100);
  EXPECT_EQ(trial.StepIndex(), 100);
  EXPECT_DOUBLE_EQ(trial.State().t_s, 100 * 1e-5);
}

TEST(PlateTrial, ATrialOfMoreStepsThanTheLimitIsRefusedBeforeItStarts) {
  PlateScenario sc;
  auto backend = MakePlateBackend(sc);
  // 0.15 s at 1e-5 s is 15 000 steps.
  EXPECT_EQ(TrialSteps(PaperProfile(DegToRad(90.0)), 0.05, 1e-5, 15000), 15000);
  try {
    PlateTrial trial(*backend, PaperProfile(DegToRad(90.0)), 0.05, 14999);
    FAIL() << "a trial over the step limit was accepted";
  } catch (const InvalidArgument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("15000 steps"), std::string::npos) << m;
    EXPECT_NE(m.find("simulation.max_steps = 14999"), std::string::npos) << m;
  }
  // The config key reads, writes and refuses a limit below one step.
  YAML::Node root = ToYaml(sc);
  root["simulation"]["max_steps"] = 20000;
  EXPECT_EQ(LoadPlateScenario(root, "test").simulation.max_steps, 20000);
  root["simulation"]["max_steps"] = 0;
  EXPECT_THROW(LoadPlateScenario(root, "test"), ConfigError);
}

TEST(PlateTrial, PassesThroughLoadingUnloadingAndRest) {
  const TrialRun r = RunPaperTrial(90.0);
  EXPECT_TRUE(r.phases.count(HopPhase::kLoading));
  EXPECT_TRUE(r.phases.count(HopPhase::kUnloading));
  EXPECT_TRUE(r.phases.count(HopPhase::kRest) || r.phases.count(HopPhase::kRebound));
  EXPECT_FALSE(r.phases.count(HopPhase::kIdle));
}

TEST(PlateTrial, MetricsOfThePaperKickAreConsistentWithTheStates) {
  const TrialRun r = RunPaperTrial(60.0);
  const HopMetrics& m = r.final;
  EXPECT_NEAR(m.depth_m, m.axis_travel_m * std::sin(DegToRad(60.0)), 1e-12);
  EXPECT_NEAR(m.slip_m, m.axis_travel_m * std::cos(DegToRad(60.0)), 1e-12);
  EXPECT_EQ(m.peak_intrusion_speed_mps, *std::max_element(r.v.begin(), r.v.end()));
  // Sliding for nearly all the drive: the load-weighted mean is the material mu, a little less for the stick.
  EXPECT_LE(m.mean_mu_eff, 0.5 + 1e-12);
  EXPECT_GT(m.mean_mu_eff, 0.45);
  EXPECT_TRUE(std::isnan(m.added_mass_kg));  // the ROM has no co-moving mass term; NaN, not a made-up zero
  // Sanity of the default (LAMMPS-fitted) terrain: of the order of the anchor's 105 mm along the axis at 60 deg.
  EXPECT_GT(m.axis_travel_m, 0.05);
  EXPECT_LT(m.axis_travel_m, 0.2);
}

TEST(PlateTrial, VariableFrictionFollowsTheTableAtTheDriveAngle) {
  const TrialRun r30 = RunPaperTrial(30.0, "table");
  const TrialRun r60 = RunPaperTrial(60.0, "table");
  EXPECT_NEAR(r30.final.mean_mu_eff, 0.37, 0.02);
  EXPECT_NEAR(r60.final.mean_mu_eff, 0.15, 0.01);
  // Shallower kicks travel further along the axis (the paper's Fig. 6 trend).
  EXPECT_GT(r30.final.axis_travel_m, r60.final.axis_travel_m);
}

}  // namespace
}  // namespace granular_hopper::core
