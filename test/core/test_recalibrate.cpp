// Recalibration: a truth that differs only in existing parameters is explained by re-fitting them.
#include <gtest/gtest.h>

#include <cstdio>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/diagnosis/recalibrate.h"
#include "truth_recording.h"

namespace granular_hopper::diagnosis {
namespace {

const std::string kRomConfig = std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/config/plate_rom.yaml";

AlignedTrial Recorded(const PlateScenario& truth, double angle_deg) {
  return Align(testing::RecordTrial(truth, angle_deg), 1e-3);
}

TEST(Recalibrate, AMiscalibratedModelIsFittedBackToTheTruthFromMotionAlone) {
  // The truth's bed is stiffer and draggier; only the pose and the command are recorded (no bed force).
  const PlateScenario model = LoadPlateScenarioFile(kRomConfig);
  PlateScenario truth = model;
  truth.terrain.spring.stiffness_N_per_m *= 2.5;
  truth.terrain.inertial.drag_Ns2_per_m2 *= 0.6;
  const std::vector<AlignedTrial> trials{Recorded(truth, 90.0), Recorded(truth, 60.0), Recorded(truth, 30.0)};
  const Recalibration fit = Recalibrate(MakeDataset(trials), model, {"spring.stiffness", "inertial.drag"});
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
  Model sc = LoadPlateScenarioFile(kRomConfig);
  try {
    SetRomParameter(sc, "spring.stifness", 1.0);
    FAIL();
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("'spring.stifness' is not one a recalibration can fit"), std::string::npos);
  }
  EXPECT_THROW(Recalibrate(Dataset{}, sc, {"spring.stiffness"}), core::InvalidArgument);
  EXPECT_THROW(MakeDataset({}), core::InvalidArgument);
  EXPECT_THROW(SetRomParameter(sc, "friction.mu", -0.1), core::InvalidArgument);
  EXPECT_THROW(SetRomParameter(sc, "friction.mu", 2.5), core::InvalidArgument);  // the friction law's own limit
  const auto names = FittableRomParameters(sc);
  EXPECT_NE(std::find(names.begin(), names.end(), "friction.mu"), names.end());  // fixed friction in the config
}

}  // namespace
}  // namespace granular_hopper::diagnosis
