// Re-simulating recorded trials and locating the mismatch per channel and phase.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/diagnosis/compare.h"
#include "granular_hopper/diagnosis/dataset.h"
#include "truth_recording.h"

namespace granular_hopper::diagnosis {
namespace {

const std::string kRomConfig = std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/config/plate_rom.yaml";

PlateRecording Record(const PlateScenario& truth) {
  testing::RecordOptions o;
  o.offset_s = 7.0;
  o.pre_samples = 5;
  o.with_terrain = true;
  PlateRecording r = testing::RecordTrial(truth, 60.0, o);
  r.source = "truth.bag";
  return r;
}

double Worst(const std::vector<Residual>& rs, const std::string& channel) {
  double w = 0.0;
  for (const Residual& r : rs) {
    if (r.channel == channel) w = std::max(w, r.nrmse);
  }
  return w;
}

TEST(Compare, ARecordingOfTheModelItselfLeavesOnlyResamplingResiduals) {
  const PlateScenario sc = LoadPlateScenarioFile(kRomConfig);
  const AlignedTrial a = Align(Record(sc), 1e-3);
  EXPECT_NEAR(a.clock_offset_s, 7.0, 1e-9);
  const Dataset data = MakeDataset({a});
  const Resimulation sim = Resimulate(data.trials.front(), Model(sc));
  EXPECT_NEAR(sim.angle_rad, core::DegToRad(60.0), 1e-9);
  const auto rs = ResidualsByPhase(data.trials.front(), sim, data.table());
  ASSERT_FALSE(rs.empty());
  for (const Residual& r : rs) {
    std::printf("[ measure  ] self: %-18s %-9s n=%3zu nrmse %.2e\n", r.channel.c_str(), diagnosis::PhaseName(r.phase),
                r.samples, r.nrmse);
    // The re-simulation drives with the command sampled at 1 kHz, linearly interpolated: a small error only.
    EXPECT_LT(r.nrmse, 0.01) << r.channel << " " << diagnosis::PhaseName(r.phase);
  }
  EXPECT_GT(Worst(rs, "terrain_normal") + Worst(rs, "depth"), 0.0);
}

TEST(Compare, AStifferTruthShowsUpInDepthAndBedForce) {
  const PlateScenario model = LoadPlateScenarioFile(kRomConfig);
  PlateScenario truth = model;
  truth.terrain.spring.stiffness_N_per_m *= 3.0;
  const Dataset data = MakeDataset({Align(Record(truth), 1e-3)});
  const auto rs = ResidualsByPhase(data.trials.front(), Resimulate(data.trials.front(), Model(model)), data.table());
  for (const Residual& r : rs) {
    std::printf("[ measure  ] stiffer truth: %-18s %-9s n=%3zu nrmse %.3f (%.3f-%.3f s)\n", r.channel.c_str(),
                diagnosis::PhaseName(r.phase), r.samples, r.nrmse, r.t_start_s, r.t_end_s);
  }
  EXPECT_GT(Worst(rs, "depth"), 0.05);
  EXPECT_GT(Worst(rs, "terrain_normal"), 0.02);
  // It concentrates after the loading: a stiffer bed gives back more as the drive falls and the plate comes to rest.
  for (const Residual& r : rs) {
    if (r.channel != "depth") continue;
    if (r.phase == diagnosis::Phase::kLoading) {
      EXPECT_LT(r.nrmse, 0.01);
    } else if (r.phase == diagnosis::Phase::kRest) {
      EXPECT_GT(r.nrmse, 0.05);
    }
  }
}

TEST(Compare, ACommandThatIsNotADownwardDriveIsRefusedNamingTheRecording) {
  const PlateScenario sc = LoadPlateScenarioFile(kRomConfig);
  PlateRecording r = Record(sc);
  for (auto& f : r.command_N.v) f.z() = -f.z();  // pulls the plate up
  const AlignedTrial a = Align(r, 1e-3);
  try {
    Resimulate(a, sc);
    FAIL();
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("'truth.bag': the drive force at its peak points"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace granular_hopper::diagnosis
