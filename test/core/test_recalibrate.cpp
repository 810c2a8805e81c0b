// Recalibration: a truth that differs only in existing parameters is explained by re-fitting them.
#include <gtest/gtest.h>

#include <cstdio>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/diagnosis/recalibrate.h"

namespace granular_hopper::diagnosis {
namespace {

const std::string kRomConfig = std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/config/plate_rom.yaml";

// A recording of the truth's trial (as the drive onset at the first sample after 3 zero samples), at 1 kHz.
AlignedTrial Recorded(const PlateScenario& truth, double angle_deg) {
  auto backend = MakePlateBackend(truth);
  const auto profile = core::PaperProfile(core::DegToRad(angle_deg));
  core::PlateTrial trial(*backend, profile, 0.05);
  PlateRecording r;
  r.source = "truth_" + std::to_string(static_cast<int>(angle_deg)) + ".bag";
  r.command_N.topic = "/plate/command";
  r.position_m.topic = "/plate/pose";
  for (int i = -3; i < 0; ++i) {
    for (Stream* s : {&r.command_N, &r.position_m}) {
      s->t_s.push_back(i * 1e-3);
      s->v.push_back(Eigen::Vector3d::Zero());
    }
  }
  const auto every = static_cast<std::int64_t>(std::llround(1e-3 / trial.TimeStep()));
  while (true) {
    const core::PlateState& s = trial.State();
    r.command_N.t_s.push_back(s.t_s);
    r.position_m.t_s.push_back(s.t_s);
    r.command_N.v.push_back(s.drive_force_N * profile.Axis_W());
    r.position_m.v.push_back(s.p_WPo_m);
    if (trial.Done()) break;
    trial.StepUntil(trial.StepIndex() + every);
  }
  return Align(r, 1e-3);
}

TEST(Recalibrate, AMiscalibratedModelIsFittedBackToTheTruthFromMotionAlone) {
  // The truth's bed is stiffer and draggier; only the pose and the command are recorded (no bed force).
  const PlateScenario model = LoadPlateScenarioFile(kRomConfig);
  PlateScenario truth = model;
  truth.terrain.spring.stiffness_N_per_m *= 2.5;
  truth.terrain.inertial.drag_Ns2_per_m2 *= 0.6;
  const std::vector<AlignedTrial> trials{Recorded(truth, 90.0), Recorded(truth, 60.0), Recorded(truth, 30.0)};
  const Recalibration fit = Recalibrate(trials, model, {"spring.stiffness", "inertial.drag"});
  std::printf(
      "[ measure  ] recalibration: stiffness %.2f (truth %.2f), drag %.2f (truth %.2f), NRMSE %.2e -> %.2e "
      "in %d iterations\n",
      fit.values.at("spring.stiffness"), truth.terrain.spring.stiffness_N_per_m, fit.values.at("inertial.drag"),
      truth.terrain.inertial.drag_Ns2_per_m2, fit.nrmse_before, fit.nrmse_after, fit.iterations);
  EXPECT_GT(fit.nrmse_before, 0.02);
  EXPECT_LT(fit.nrmse_after, 2e-3);
  EXPECT_NEAR(fit.values.at("spring.stiffness"), truth.terrain.spring.stiffness_N_per_m,
              0.02 * truth.terrain.spring.stiffness_N_per_m);
  EXPECT_NEAR(fit.values.at("inertial.drag"), truth.terrain.inertial.drag_Ns2_per_m2,
              0.02 * truth.terrain.inertial.drag_Ns2_per_m2);
  EXPECT_EQ(GetRomParameter(fit.scenario, "spring.stiffness"), fit.values.at("spring.stiffness"));
}

TEST(Recalibrate, UnknownParametersAndEmptyInputsAreRefused) {
  PlateScenario sc = LoadPlateScenarioFile(kRomConfig);
  try {
    SetRomParameter(sc, "spring.stifness", 1.0);
    FAIL();
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("'spring.stifness' is not one a recalibration can fit"), std::string::npos);
  }
  EXPECT_THROW(Recalibrate({}, sc, {"spring.stiffness"}), core::InvalidArgument);
  EXPECT_THROW(SetRomParameter(sc, "friction.mu", -0.1), core::InvalidArgument);
  EXPECT_THROW(SetRomParameter(sc, "friction.mu", 2.5), core::InvalidArgument);  // the friction law's own limit
  const auto names = FittableRomParameters(sc);
  EXPECT_NE(std::find(names.begin(), names.end(), "friction.mu"), names.end());  // fixed friction in the config
}

}  // namespace
}  // namespace granular_hopper::diagnosis
