// The diagnosis proven on concealed effects: every case of the generator diagnosed right, with the term
// named, its value recovered, the held-out error lowered; no discovery on the null cases.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "../test_util.h"
#include "granular_hopper/diagnosis/concealed.h"
#include "granular_hopper/diagnosis/diagnose.h"
#include "granular_hopper/diagnosis/report.h"

namespace granular_hopper::diagnosis {
namespace {

const std::string kRomConfig = std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/config/plate_rom.yaml";

std::vector<AlignedTrial> AlignAll(const std::vector<PlateRecording>& recordings) {
  std::vector<AlignedTrial> out;
  for (const PlateRecording& r : recordings) out.push_back(Align(r, 1e-3));
  return out;
}

void Print(const ConcealedCase& c, const Diagnosis& d) {
  const auto effect = EffectSize(c);
  std::printf(
      "[ measure  ] case %s (%s): verdict %s (expected %s%s%s); effect RMS depth %.2f mm, slip %.2f mm, "
      "noise %.2f mm\n",
      c.name.c_str(), c.group.c_str(), d.verdict.c_str(), c.expected_verdict.c_str(),
      c.expected_family.empty() ? "" : ", ", c.expected_family.c_str(), effect.at("depth_m") * 1e3,
      effect.at("slip_m") * 1e3, c.record.pose_sigma_m * 1e3);
  if (!c.hidden_formula.empty()) std::printf("[ measure  ]   truth: %s\n", c.hidden_formula.c_str());
  for (const MissingTerm& m : d.missing_physics)
    std::printf("[ measure  ]   found %s (%s)%s%s\n", m.term.c_str(), m.source.c_str(), m.formula.empty() ? "" : ": ",
                m.formula.c_str());
  for (const MeasurementFault& m : d.measurement)
    std::printf("[ measure  ]   fault %s %s = %.4g\n", m.kind.c_str(), m.channel.c_str(), m.estimate);
  std::printf("[ measure  ]   noise test: recalibrated %s (%.2f), final %s (%.2f); noise NRMSE %.3e\n",
              d.recalibrated_test.passes ? "passes" : "fails", d.recalibrated_test.size_overall,
              d.final_test.passes ? "passes" : "fails", d.final_test.size_overall,
              d.noise_nrmse.empty() ? 0.0 : d.noise_nrmse.front());
  std::printf("[ measure  ]   NRMSE train/held-out: baseline %.3e/%.3e recalibrated %.3e/%.3e augmented %.3e/%.3e\n",
              d.baseline.train_nrmse, d.baseline.heldout_nrmse, d.recalibrated_fit.train_nrmse,
              d.recalibrated_fit.heldout_nrmse, d.augmented.train_nrmse, d.augmented.heldout_nrmse);
  for (const TermFit& f : d.candidates)
    std::printf("[ measure  ]   candidate %-26s dBIC %9.1f\n", f.term.c_str(), f.delta_bic);
  for (const MissingTerm& m : d.missing_physics) {
    for (const auto& [p, v] : m.parameters) {
      const auto ci = m.ci95.count(p) ? m.ci95.at(p) : std::make_pair(0.0, 0.0);
      const double truth = c.truth_values.count(p) ? c.truth_values.at(p) : 0.0;
      std::printf("[ measure  ]   %s %s = %.4g (truth %.4g), 95%% CI [%.4g, %.4g]\n", m.term.c_str(), p.c_str(), v,
                  truth, ci.first, ci.second);
    }
  }
  for (const std::string& line : d.reasoning) std::printf("[ measure  ]   > %s\n", line.c_str());
  std::printf("[ measure  ]   mismatch: %s in %s, %.3f-%.3f s, share %.2f; %zu simulations\n",
              d.mismatch.channel.c_str(), diagnosis::PhaseName(d.mismatch.phase), d.mismatch.t_start_s,
              d.mismatch.t_end_s, d.mismatch.share, static_cast<std::size_t>(d.simulations));
}

TEST(EstimateNoise, RecoversTheSigmaOfWhiteNoiseOnASmoothSignal) {
  // A plate-like depth history (100 mm over 0.15 s at 1 kHz) plus Gaussian noise of 1 mm; and the same signal clean.
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1e-3);
  std::vector<double> noisy, clean;
  for (int i = 0; i < 1000; ++i) {
    const double t = 1e-3 * (i % 150);
    const double x = 0.1 * (1.0 - std::cos(M_PI * t / 0.15)) / 2.0;
    clean.push_back(x);
    noisy.push_back(x + noise(rng));
  }
  EXPECT_NEAR(EstimateNoise(noisy), 1e-3, 0.1e-3);
  EXPECT_LT(EstimateNoise(clean), 1e-5);
}

class ConcealedCaseTest : public ::testing::TestWithParam<std::string> {};

// The case table's cases are slow to diagnose in full; fewer bootstrap resamples keep the suite short (the
// intervals are not what these tests check).
DiagnosisOptions CaseOptions() {
  DiagnosisOptions o;
  o.bootstrap = 8;
  return o;
}

TEST_P(ConcealedCaseTest, IsDiagnosedRight) {
  const ConcealedCase c = MakeConcealedCase(GetParam(), LoadPlateScenarioFile(kRomConfig));
  const Diagnosis d = Diagnose(AlignAll(RecordCase(c)), c.model, CaseOptions());
  Print(c, d);
  EXPECT_EQ(d.verdict, c.expected_verdict);
  if (c.expected_verdict == "missing_physics") {
    ASSERT_FALSE(d.missing_physics.empty()) << "the verdict rests on an unexplained residual only";
    // Every term added is of the hidden effect's family: no false discovery.
    for (const MissingTerm& m : d.missing_physics) EXPECT_EQ(FamilyOf(m.term), c.expected_family) << m.term;
    for (const auto& [p, v] : d.missing_physics.front().parameters) {
      if (c.truth_values.count(p)) {
        EXPECT_NEAR(v, c.truth_values.at(p), 0.25 * c.truth_values.at(p)) << p;
      }
    }
    if (!std::isnan(d.augmented.heldout_nrmse)) {
      EXPECT_LT(d.augmented.heldout_nrmse, d.recalibrated_fit.heldout_nrmse);
    }
  } else {
    EXPECT_TRUE(d.missing_physics.empty());
  }
  if (c.expected_verdict == "measurement") {
    ASSERT_FALSE(d.measurement.empty());
    // No held-out score for a recording fault, and the JSON says why rather than a bare null.
    EXPECT_NE(d.augmented.heldout_note.find("recording fault"), std::string::npos) << d.augmented.heldout_note;
    bool found = false;
    for (const MeasurementFault& m : d.measurement) {
      EXPECT_EQ(m.kind, c.fault_kind);
      if (m.kind == "pose_delay") found = std::abs(m.estimate - c.fault_value) < 1e-3;
      // A depth gain and the inverse slip gain explain the recordings alike; either is the fault.
      if (m.kind == "channel_scale")
        found = found || (m.channel == "depth" && std::abs(m.estimate - c.fault_value) < 0.01) ||
                (m.channel == "slip" && std::abs(m.estimate - 1.0 / c.fault_value) < 0.01);
    }
    EXPECT_TRUE(found) << "estimate " << d.measurement.front().estimate << " against " << c.fault_value;
  }
  if (c.expected_verdict == "parameters_only" || c.expected_verdict == "consistent") {
    EXPECT_TRUE(d.final_test.passes) << "a verdict that nothing is missing must pass the noise test";
  }
  if (c.expected_verdict == "confounded") {
    for (const std::string& t : c.confounded_terms)
      EXPECT_NE(std::find(d.confounded_with.begin(), d.confounded_with.end(), t), d.confounded_with.end()) << t;
  }
}

// A plate case takes 2-80 s to diagnose on 2 cores: by default one or two of each group run, the quicker ones that
// still cover each path of the diagnosis (a named law, a discovered form, physics the ROM has no law for, both null
// verdicts, confounding, both faults, the paper's one trial per angle).
std::vector<std::string> CasesToRun() {
  if (gh_test::AllConcealedCases()) return ConcealedCaseNames();
  return {"plastic_deformation",         "angle_dependent_friction", "parameters_only", "consistent", "confounded",
          "damping_growing_with_depth",  "bulldozing_linear",        "slip_viscous",    "pose_delay", "depth_gain",
          "friction_one_trial_per_angle"};
}

INSTANTIATE_TEST_SUITE_P(Diagnosis, ConcealedCaseTest, ::testing::ValuesIn(CasesToRun()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace granular_hopper::diagnosis

namespace granular_hopper::diagnosis {
namespace {

TEST(Confounded, TheProposedTrialSeparatesTheTerms) {
  ConcealedCase c = MakeConcealedCase("confounded", LoadPlateScenarioFile(kRomConfig));
  const auto one_trial = AlignAll(RecordCase(c));
  const Diagnosis first = Diagnose(one_trial, c.model, CaseOptions());
  ASSERT_EQ(first.verdict, "confounded");
  // One trial holds nothing out: the JSON says so instead of a bare null.
  const std::string json = DiagnosisJson(first, MakeDataset(one_trial));
  EXPECT_NE(json.find("\"heldout_nrmse\": null, \"heldout_note\": \"not computed: with one trial"), std::string::npos)
      << json.substr(0, 2000);
  const SeparatingTrial& s = first.separating_trial;
  std::printf(
      "[ measure  ] proposed trial: %.0f deg, %.0f N over %.3f s (models differ by %.2f mm depth, %.2f mm slip, "
      "%.1f x noise)\n",
      s.angle_deg, s.f_max_N, s.t_end_s, s.depth_difference_m * 1e3, s.slip_difference_m * 1e3, s.noise_ratio);
  EXPECT_GT(s.noise_ratio, 3.0);
  // Run it on the truth (the "rig"), and diagnose again with it.
  c.trials.push_back({s.angle_deg, s.f_max_N, s.t_end_s});
  c.expected_verdict = "missing_physics";
  const Diagnosis second = Diagnose(AlignAll(RecordCase(c)), c.model, CaseOptions());
  Print(c, second);
  EXPECT_EQ(second.verdict, "missing_physics");
  ASSERT_FALSE(second.missing_physics.empty());
  EXPECT_EQ(second.missing_physics.front().term, c.hidden_term);
}

}  // namespace
}  // namespace granular_hopper::diagnosis
