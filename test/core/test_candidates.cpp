// Missing-term search: a term the model lacks is found and supported by BIC even with another parameter
// miscalibrated at the same time; with nothing missing, no term is supported.
#include <gtest/gtest.h>

#include <cstdio>

#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/diagnosis/candidates.h"
#include "truth_recording.h"

namespace granular_hopper::diagnosis {
namespace {

const std::string kRomConfig = std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/config/plate_rom.yaml";

// The truth's trial recorded at 1 kHz, pose only, with Gaussian position noise of sigma_m (fixed seed).
AlignedTrial Noisy(const PlateScenario& truth, double angle_deg, double sigma_m, unsigned seed) {
  testing::RecordOptions o;
  o.pose_sigma_m = sigma_m;
  o.seed = seed;
  return Align(testing::RecordTrial(truth, angle_deg, o), 1e-3);
}

std::vector<AlignedTrial> ThreeAngles(const PlateScenario& truth) {
  return {Noisy(truth, 90.0, 2e-4, 1), Noisy(truth, 60.0, 2e-4, 2), Noisy(truth, 30.0, 2e-4, 3)};
}

struct Search {
  Recalibration recalibrated;
  std::vector<TermFit> fits;
};

// The existing parameters recalibrated, then one round of the term search on top of them.
Search RecalibrateThenSearch(const std::vector<AlignedTrial>& trials, const PlateScenario& model,
                             const std::vector<std::string>& existing) {
  Search s;
  const Dataset data = MakeDataset(trials);
  s.recalibrated = Recalibrate(data, model, existing);
  const double bic = Bic(s.recalibrated.channel_rss_after, s.recalibrated.channel_count, existing.size());
  s.fits = SearchTerms(data, s.recalibrated.scenario, existing, bic);
  return s;
}

TEST(MissingTerms, ViscousDampingIsFoundDespiteAMiscalibratedStiffness) {
  PlateScenario model = LoadPlateScenarioFile(kRomConfig);
  model.terrain.damper.enabled = false;
  PlateScenario truth = LoadPlateScenarioFile(kRomConfig);
  truth.terrain.damper.damping_Ns_per_m = 60.0;
  truth.terrain.spring.stiffness_N_per_m *= 1.5;
  const Search s = RecalibrateThenSearch(ThreeAngles(truth), model, {"spring.stiffness", "inertial.drag"});
  std::printf("[ measure  ] recalibrated only: NRMSE %.2e -> %.2e\n", s.recalibrated.nrmse_before,
              s.recalibrated.nrmse_after);
  for (const TermFit& f : s.fits) {
    std::printf("[ measure  ] term %-22s NRMSE %.2e  delta BIC %.1f", f.term.c_str(), f.nrmse, f.delta_bic);
    for (const auto& [name, value] : f.parameters) std::printf("  %s = %.2f", name.c_str(), value);
    std::printf("\n");
  }
  ASSERT_FALSE(s.fits.empty());
  EXPECT_EQ(s.fits.front().term, "viscous_damping");
  EXPECT_LT(s.fits.front().delta_bic, -10.0);
  EXPECT_NEAR(s.fits.front().parameters.at("damper.damping"), 60.0, 12.0);
}

TEST(MissingTerms, NothingMissingSupportsNoTerm) {
  PlateScenario model = LoadPlateScenarioFile(kRomConfig);
  model.terrain.damper.enabled = false;
  const Search s = RecalibrateThenSearch(ThreeAngles(model), model, {"spring.stiffness", "inertial.drag"});
  for (const TermFit& f : s.fits) {
    std::printf("[ measure  ] null: term %-22s delta BIC %.1f\n", f.term.c_str(), f.delta_bic);
    EXPECT_GT(f.delta_bic, -2.0) << f.term;
  }
}

}  // namespace
}  // namespace granular_hopper::diagnosis
