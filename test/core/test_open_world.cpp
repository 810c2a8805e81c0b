// The diagnosis in the open world: the residual test tells noise from model error, the discovery finds a term the
// ROM has no law for in the force residual, and a recording fault is told from physics.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "granular_hopper/diagnosis/diagnose.h"
#include "granular_hopper/diagnosis/measurement.h"
#include "granular_hopper/diagnosis/residual_test.h"
#include "truth_recording.h"

namespace granular_hopper::diagnosis {
namespace {

const std::string kRomConfig = std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/config/plate_rom.yaml";

PlateScenario RomModel() { return LoadPlateScenarioFile(kRomConfig); }

// Trials of the truth at 90/60/30 deg and 500/350 N, pose noise sigma_m.
Dataset Record(const PlateScenario& truth, double sigma_m, bool with_terrain = false) {
  std::vector<AlignedTrial> trials;
  unsigned seed = 3;
  for (double angle : {90.0, 60.0, 30.0}) {
    for (double f : {500.0, 350.0}) {
      RecordOptions o;
      o.pose_sigma_m = sigma_m;
      o.terrain_sigma_N = with_terrain ? 2.0 : 0.0;
      o.with_terrain = with_terrain;
      o.seed = seed++;
      trials.push_back(Align(SimulateRecording(truth, {angle, f, 0.1}, o, "t" + std::to_string(seed)), 1e-3));
    }
  }
  return MakeDataset(trials);
}

std::vector<Resimulation> Sims(const Dataset& d, const PlateScenario& model) {
  std::vector<Resimulation> out;
  for (const TrialData& t : d.trials) out.push_back(Resimulate(t.aligned, model));
  return out;
}

TEST(ChiSquare, UpperTailMatchesKnownQuantiles) {
  EXPECT_NEAR(ChiSquareUpperTail(18.307, 10.0), 0.05, 0.003);  // 95 % point of chi2(10)
  EXPECT_NEAR(ChiSquareUpperTail(29.588, 10.0), 0.001, 0.0003);
  EXPECT_NEAR(ChiSquareUpperTail(10.0, 10.0), 0.44, 0.01);
}

TEST(ResidualTest, NoiseOnlyPassesAndAModelErrorFailsWhereItIs) {
  const PlateScenario model = RomModel();
  const Dataset data = Record(model, 1e-3);
  const ResidualTest same = TestResiduals(data, Sims(data, model));
  std::printf("[ measure  ] the model against its own noisy recordings: %.3f x noise RMS\n", same.size_overall);
  EXPECT_TRUE(same.passes);
  EXPECT_NEAR(same.size_overall, 1.0, 0.15);
  // A bed with 30 % more drag than the model's: the residual is smooth, several times the 1 mm noise.
  PlateScenario draggier = model;
  draggier.terrain.inertial.drag_Ns2_per_m2 *= 1.3;
  const ResidualTest off = TestResiduals(data, Sims(data, draggier));
  ASSERT_FALSE(off.passes);
  const CellTest& worst = off.cells[static_cast<std::size_t>(off.worst)];
  std::printf("[ measure  ] 30 %% more drag: worst cell %s/%s, %.2f noise units, p %.2g, %zu trials\n",
              worst.channel.c_str(), diagnosis::PhaseName(worst.phase), worst.size, worst.p_value, worst.trials.size());
  EXPECT_TRUE(worst.channel == "depth" || worst.channel == "slip") << worst.channel;
  EXPECT_GT(worst.size, 1.0);
  EXPECT_LT(worst.p_value, 1e-6);
}

TEST(ResidualTest, AMisjudgedNoiseLevelAloneDoesNotFail) {
  // White noise 25 % above what the estimate says is large but white: the test needs both.
  const PlateScenario model = RomModel();
  Dataset data = Record(model, 1e-3);
  for (TrialData& t : data.trials) {
    for (double& s : t.noise) s /= 1.25;
  }
  EXPECT_TRUE(TestResiduals(data, Sims(data, model)).passes);
}

TEST(Discovery, FindsAndNamesATermTheRomHasNoLawFor) {
  // The truth: the grains piled ahead of the plate resist its slip with a force growing with depth (bulldozing),
  // k z sgn(u) along -x. The ROM has no such law.
  const PlateScenario model = RomModel();
  PlateScenario truth = model;
  truth.terrain.extra_terms.push_back(rom::ExtraTerm("pile", rom::TermDirection::kTangential,
                                                     {rom::Feature::kDepth, rom::Feature::kSignVSlip}, 1500.0));
  const Dataset data = Record(truth, 1e-3);
  // As the diagnosis does: on the model recalibrated to the recordings, its parameters re-fitted alongside.
  const std::vector<std::string> names = FittableRomParameters(model);
  const Discovery d = Discover(data, Recalibrate(data, model, names).scenario, names);
  std::printf(
      "[ measure  ] discovery: %s = %s; force residual %.2f N (noise %.3f N); residual NRMSE %.3e, explained "
      "%.3e\n",
      d.name.c_str(), d.formula.c_str(), d.residual_rms_N, d.sigma_N, d.residual_nrmse, d.explained_nrmse);
  for (const auto& [label, p] : d.inclusion) std::printf("[ measure  ]   inclusion %-40s %.2f\n", label.c_str(), p);
  ASSERT_FALSE(d.terms.empty()) << d.why_not;
  EXPECT_EQ(d.name, "bulldozing");
  EXPECT_GT(d.explained_nrmse, 0.5 * d.residual_nrmse);
}

TEST(Discovery, FindsNothingWhenNothingIsMissing) {
  const PlateScenario model = RomModel();
  const Dataset data = Record(model, 1e-3);
  const Discovery d = Discover(data, model, FittableRomParameters(model));
  EXPECT_TRUE(d.terms.empty()) << d.formula;
}

TEST(Measurement, APoseDelayIsMeasuredNotModelledAsPhysics) {
  const PlateScenario model = RomModel();
  const Dataset clean = Record(model, 1e-3);
  // The pose stream lags the command by 6 ms: each recorded pose is the plate's 6 ms earlier.
  Dataset late = clean;
  for (TrialData& t : late.trials) {
    auto& p = t.aligned.position_m;
    std::vector<Eigen::Vector3d> shifted(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) shifted[i] = p[i >= 6 ? i - 6 : 0];
    p = shifted;
    t.channels = Channels(p, nullptr);
  }
  const Diagnosis d = Diagnose(late, model);
  for (const std::string& line : d.reasoning) std::printf("[ measure  ]   > %s\n", line.c_str());
  ASSERT_EQ(d.verdict, "measurement");
  ASSERT_EQ(d.measurement.size(), 1u);
  EXPECT_EQ(d.measurement[0].kind, "pose_delay");
  EXPECT_NEAR(d.measurement[0].estimate, 6e-3, 0.5e-3);
  EXPECT_TRUE(d.missing_physics.empty());
}

TEST(Measurement, AChannelScaleErrorIsMeasured) {
  const PlateScenario model = RomModel();
  const Dataset clean = Record(model, 1e-3);
  Dataset scaled = clean;  // depth reads 8 % high
  for (TrialData& t : scaled.trials) {
    for (double& x : t.channels[0]) x *= 1.08;
  }
  const Diagnosis d = Diagnose(scaled, model);
  for (const std::string& line : d.reasoning) std::printf("[ measure  ]   > %s\n", line.c_str());
  ASSERT_EQ(d.verdict, "measurement");
  // Depth reading 8 % high and slip reading 1/1.08 low explain the recordings alike (the bed's parameters take up
  // the rest): either is the fault, and the depth gain is among those reported.
  bool depth = false;
  for (const MeasurementFault& m : d.measurement) {
    EXPECT_EQ(m.kind, "channel_scale");
    if (m.channel == "depth") {
      depth = true;
      EXPECT_NEAR(m.estimate, 1.08, 0.01);
    } else {
      EXPECT_EQ(m.channel, "slip");
      EXPECT_NEAR(m.estimate, 1.0 / 1.08, 0.01);
    }
  }
  EXPECT_TRUE(depth);
}

}  // namespace
}  // namespace granular_hopper::diagnosis
