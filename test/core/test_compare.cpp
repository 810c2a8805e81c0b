// Re-simulating recorded trials and locating the mismatch per channel and phase.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/diagnosis/compare.h"

namespace granular_hopper::diagnosis {
namespace {

const std::string kRomConfig = std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/config/plate_rom.yaml";

// A "real" recording written by a truth model: the paper's kick at 60 deg, recorded at 1 kHz on a clock offset by
// 7 s, from 5 ms before the drive.
PlateRecording Record(const PlateScenario& truth, double angle_deg = 60.0) {
  auto backend = MakePlateBackend(truth);
  const auto profile = core::PaperProfile(core::DegToRad(angle_deg));
  core::PlateTrial trial(*backend, profile, 0.05);
  PlateRecording r;
  r.source = "truth.bag";
  r.command_N.topic = "/plate/command";
  r.position_m.topic = "/plate/pose";
  r.terrain_N = Stream{"/plate/terrain_wrench", {}, {}};
  const double offset = 7.0;
  for (int i = -5; i < 0; ++i) {
    for (Stream* s : {&r.command_N, &r.position_m, &*r.terrain_N}) {
      s->t_s.push_back(offset + i * 1e-3);
      s->v.push_back(Eigen::Vector3d::Zero());
    }
  }
  const auto every = static_cast<std::int64_t>(std::llround(1e-3 / trial.TimeStep()));
  while (true) {
    const core::PlateState& s = trial.State();
    for (Stream* st : {&r.command_N, &r.position_m, &*r.terrain_N}) st->t_s.push_back(offset + s.t_s);
    r.command_N.v.push_back(s.drive_force_N * profile.Axis_W());
    r.position_m.v.push_back(s.p_WPo_m);
    r.terrain_N->v.push_back(s.F_Po_W_N);
    if (trial.Done()) break;
    trial.StepUntil(trial.StepIndex() + every);
  }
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
  const Resimulation sim = Resimulate(a, sc);
  EXPECT_NEAR(sim.angle_rad, core::DegToRad(60.0), 1e-9);
  const auto rs = ResidualsByPhase(a, sim);
  ASSERT_FALSE(rs.empty());
  for (const Residual& r : rs) {
    std::printf("[ measure  ] self: %-18s %-9s n=%3zu nrmse %.2e\n", r.channel.c_str(), core::PhaseName(r.phase),
                r.samples, r.nrmse);
    // The re-simulation drives with the command sampled at 1 kHz, linearly interpolated: a small error only.
    EXPECT_LT(r.nrmse, 0.01) << r.channel << " " << core::PhaseName(r.phase);
  }
  EXPECT_GT(Worst(rs, "terrain_normal") + Worst(rs, "depth"), 0.0);
}

TEST(Compare, AStifferTruthShowsUpInDepthAndBedForce) {
  const PlateScenario model = LoadPlateScenarioFile(kRomConfig);
  PlateScenario truth = model;
  truth.terrain.spring.stiffness_N_per_m *= 3.0;
  const AlignedTrial a = Align(Record(truth), 1e-3);
  const auto rs = ResidualsByPhase(a, Resimulate(a, model));
  for (const Residual& r : rs) {
    std::printf("[ measure  ] stiffer truth: %-18s %-9s n=%3zu nrmse %.3f (%.3f-%.3f s)\n", r.channel.c_str(),
                core::PhaseName(r.phase), r.samples, r.nrmse, r.t_start_s, r.t_end_s);
  }
  EXPECT_GT(Worst(rs, "depth"), 0.05);
  EXPECT_GT(Worst(rs, "terrain_normal"), 0.02);
  // It concentrates after the loading: a stiffer bed gives back more as the drive falls and the plate comes to rest.
  for (const Residual& r : rs) {
    if (r.channel != "depth") continue;
    if (r.phase == core::HopPhase::kLoading) {
      EXPECT_LT(r.nrmse, 0.01);
    } else if (r.phase == core::HopPhase::kRest) {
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
