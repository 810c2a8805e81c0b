// Recordings as real rigs deliver them: the realism layers, the noise model estimated from the recordings, streams
// seen on the grid without interpolation, outliers; and the diagnosis staying right on recordings so delivered.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "../test_util.h"
#include "granular_hopper/core/errors.h"
#include "granular_hopper/diagnosis/concealed.h"
#include "granular_hopper/diagnosis/diagnose.h"
#include "granular_hopper/diagnosis/realism.h"

namespace granular_hopper::diagnosis {
namespace {

const std::string kRobotConfig = std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/config/robot_rom.yaml";
const std::string kPlateConfig = std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/config/plate_rom.yaml";

// An AR(1) noise n_k = a n_(k-1) + e_k, e of sigma_e, in runs of `length` samples started from its stationary law.
std::vector<std::vector<double>> Ar1Runs(double a, double sigma_e, std::size_t runs, std::size_t length,
                                         unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> e(0.0, sigma_e);
  std::vector<std::vector<double>> out(runs);
  for (auto& run : out) {
    double x = e(rng) / std::sqrt(1.0 - a * a);
    for (std::size_t i = 0; i < length; ++i) {
      run.push_back(x);
      x = a * x + e(rng);
    }
  }
  return out;
}

double LagOneCorrelation(const std::vector<double>& x) {
  double c0 = 0.0, c1 = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    c0 += x[i] * x[i];
    if (i > 0) c1 += x[i] * x[i - 1];
  }
  return c1 / c0;
}

TEST(NoiseModel, FitsTheAutoregressionOfAColouredNoiseAndNoneOfAWhiteOne) {
  // Twelve runs of 100 samples (a robot standing 0.1 s before each of twelve hops at 1 kHz). The marginal sigma of so
  // correlated a noise is known to ~6 % from them (some 130 independent samples), the coefficient to ~0.02.
  const NoiseModel m = FitNoiseModel(Ar1Runs(0.8, 1e-3, 12, 100, 3));
  ASSERT_FALSE(m.white());
  EXPECT_EQ(m.source, NoiseModel::Source::kRest);
  EXPECT_EQ(m.samples, 1200u);
  EXPECT_NEAR(m.ar.front(), 0.8, 0.05);
  EXPECT_NEAR(m.sigma, 1e-3 / std::sqrt(1.0 - 0.64), 0.2e-3);  // the marginal sigma
  EXPECT_NEAR(m.innovation_sigma, 1e-3, 0.06e-3);
  // A white noise: no coefficient beyond what 600 samples resolve (BIC may keep one of ~0.1 by chance, 1/sqrt(600) is
  // 0.04), so nothing a whitening would change by more than a tenth.
  auto small = [](const NoiseModel& n) {
    double sum = 0.0;
    for (double a : n.ar) sum += std::abs(a);
    return sum < 0.15;
  };
  const NoiseModel w = FitNoiseModel(Ar1Runs(0.0, 1e-3, 6, 100, 4));
  EXPECT_TRUE(small(w)) << w.ar.size() << " coefficients, the first " << w.ar.front();
  EXPECT_NEAR(w.sigma, 1e-3, 0.08e-3);
  // The robot stands somewhere else before each hop: each run's own mean is taken out, not one for all.
  auto moved = Ar1Runs(0.0, 1e-3, 6, 100, 5);
  for (std::size_t r = 0; r < moved.size(); ++r) {
    for (double& x : moved[r]) x += 0.05 * static_cast<double>(r);
  }
  const NoiseModel m_moved = FitNoiseModel(moved);
  EXPECT_TRUE(small(m_moved)) << m_moved.ar.size() << " coefficients, the first " << m_moved.ar.front();
  EXPECT_NEAR(m_moved.sigma, 1e-3, 0.08e-3);
}

TEST(NoiseModel, WhitensItsNoiseToUncorrelatedSamplesOfTheMarginalSigma) {
  const auto runs = Ar1Runs(0.9, 1.0, 1, 20000, 6);
  const NoiseModel m = FitNoiseModel(runs);
  ASSERT_FALSE(m.white());
  std::vector<double> w(runs[0].size());
  Whiten(m, runs[0].data(), w.size(), w.data());
  EXPECT_NEAR(LagOneCorrelation(runs[0]), 0.9, 0.02);
  EXPECT_NEAR(LagOneCorrelation(w), 0.0, 0.03);
  double ss = 0.0;
  for (double x : w) ss += x * x;
  EXPECT_NEAR(std::sqrt(ss / static_cast<double>(w.size())), m.sigma, 0.03 * m.sigma);
  // The first sample of a run is the sample itself (scaled by one): the exact start of the filter.
  EXPECT_DOUBLE_EQ(w[0], runs[0][0]);
  // White noise is left as it is.
  const NoiseModel white = WhiteNoise(1.0, NoiseModel::Source::kHighFrequency);
  std::vector<double> same(runs[0].size());
  Whiten(white, runs[0].data(), same.size(), same.data());
  EXPECT_EQ(same, runs[0]);
}

TEST(Realism, ParsesLayerNamesAndRefusesUnknownOnes) {
  EXPECT_EQ(ParseRealism("all").size(), RealismTable().size());
  const std::vector<Realism> two = ParseRealism("outliers,filtered");
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[0], Realism::kFiltered);  // table order
  EXPECT_EQ(two[1], Realism::kOutliers);
  const std::string why = gh_test::ErrorOf([] { ParseRealism("filtered,blurry"); });
  EXPECT_NE(why.find("'blurry'"), std::string::npos) << why;
  EXPECT_NE(why.find("occlusion"), std::string::npos) << why;
}

// A body thrown up at 1 kHz for 0.5 s: x = 1.5 t, z = 2 t - g t^2 / 2, pitch = -3 t; and with 1 mm / 1 mrad of noise.
Eigen::Vector3d Thrown(double t) { return {1.5 * t, 2.0 * t - 0.5 * 9.81 * t * t, -3.0 * t}; }
std::pair<Stream, Stream> ThrownStreams() {
  Stream clean{"/hopper/body_pose", {}, {}}, noisy = clean;
  std::mt19937 rng(8);
  std::normal_distribution<double> n(0.0, 1e-3);
  for (int i = 0; i <= 500; ++i) {
    const double t = 100.0 + 1e-3 * i;
    clean.t_s.push_back(t);
    clean.v.push_back(Thrown(t - 100.0));
    noisy.t_s.push_back(t);
    noisy.v.push_back(clean.v.back() + Eigen::Vector3d(n(rng), n(rng), n(rng)));
  }
  return {clean, noisy};
}

// The delivered stream less the truth at its own stamps.
std::vector<Eigen::Vector3d> Errors(const Stream& s) {
  std::vector<Eigen::Vector3d> e;
  for (std::size_t i = 0; i < s.size(); ++i) e.push_back(s.v[i] - Thrown(s.t_s[i] - 100.0));
  return e;
}

TEST(Realism, EachLayerDeliversWhatItSays) {
  const auto [clean, noisy] = ThrownStreams();
  auto deliver = [&](Realism l) { return DeliverStream(clean, noisy, {l}, 21, 22, true); };
  {
    // Filtered: the same sigma, strongly correlated from sample to sample.
    const auto e = Errors(deliver(Realism::kFiltered));
    std::vector<double> x;
    double ss = 0.0;
    for (std::size_t i = 20; i < e.size(); ++i) x.push_back(e[i].x()), ss += e[i].x() * e[i].x();
    EXPECT_GT(LagOneCorrelation(x), 0.8);
    EXPECT_NEAR(std::sqrt(ss / static_cast<double>(x.size())), 1e-3, 0.35e-3);
  }
  {
    // Phase: every stamp off the grid by one offset in [0.08, 0.82] ms, each value the truth there plus the noise.
    const Stream s = deliver(Realism::kPhase);
    const double phase = s.t_s[0] - clean.t_s[0];
    EXPECT_GE(phase, 0.8e-4);
    EXPECT_LE(phase, 8.2e-4);
    for (std::size_t i = 1; i < s.size(); ++i) EXPECT_NEAR(s.t_s[i] - clean.t_s[i], phase, 1e-9);
    for (const Eigen::Vector3d& e : Errors(s)) EXPECT_LT(e.cwiseAbs().maxCoeff(), 6e-3);
  }
  {
    // Rate: a slower stream, its spacing one of the rig rates' periods with a little jitter.
    const Stream s = deliver(Realism::kRate);
    std::vector<double> d;
    for (std::size_t i = 1; i < s.size(); ++i) d.push_back(s.t_s[i] - s.t_s[i - 1]);
    std::sort(d.begin(), d.end());
    const double period = d[d.size() / 2];
    EXPECT_GE(period, 1.0 / 510.0);
    EXPECT_LE(period, 1.0 / 99.0);
    EXPECT_GT(d.back() - d.front(), 0.0);  // jittered
    for (const Eigen::Vector3d& e : Errors(s)) EXPECT_LT(e.cwiseAbs().maxCoeff(), 6e-3);
  }
  {
    // Clock: stamps stretched from the stream's start by 0.5 %.
    const Stream s = deliver(Realism::kClock);
    ASSERT_EQ(s.size(), clean.size());
    EXPECT_NEAR(s.t_s.back() - s.t_s.front(), 1.005 * (clean.t_s.back() - clean.t_s.front()), 1e-9);
  }
  {
    // Occlusion: about 4 % lost, in bursts (gaps of 10 ms or more).
    const Stream s = deliver(Realism::kOcclusion);
    EXPECT_NEAR(static_cast<double>(clean.size() - s.size()), 0.04 * clean.size(), 2.0);
    double longest = 0.0;
    for (std::size_t i = 1; i < s.size(); ++i) longest = std::max(longest, s.t_s[i] - s.t_s[i - 1]);
    EXPECT_GE(longest, 0.01);
  }
  {
    // Outliers: three samples metres or radians off, the rest as they were.
    const auto e = Errors(deliver(Realism::kOutliers));
    const auto off =
        std::count_if(e.begin(), e.end(), [](const Eigen::Vector3d& x) { return x.cwiseAbs().maxCoeff() > 0.4; });
    EXPECT_EQ(off, 3);
  }
}

TEST(ViewStream, KeepsEachSampleInItsSlotWithoutInterpolating) {
  // A 200 Hz stream 0.4 ms off a 1 ms grid, with 30 ms missing.
  Stream s{"/plate/pose", {}, {}};
  for (int i = -20; i <= 100; ++i) {
    const double t = 50.0 + 0.005 * i + 4e-4;
    if (t > 50.2 && t < 50.23) continue;
    s.t_s.push_back(t);
    s.v.emplace_back(static_cast<double>(i), 0.0, 0.0);
  }
  std::vector<double> grid;
  for (int i = 0; i <= 500; ++i) grid.push_back(50.0 + 1e-3 * i);
  const StreamView v = ViewStream(s, grid, 50.0, 0.1);
  std::size_t present = 0;
  for (std::size_t i = 0; i < v.slots(); ++i) {
    if (!v.present[i]) continue;
    ++present;
    EXPECT_NEAR(v.offset_s[i], 4e-4, 1e-9);
    // The sample itself, not a blend of two.
    EXPECT_EQ(v.v[i].x(), std::round(v.v[i].x()));
  }
  EXPECT_EQ(present, v.recorded);
  EXPECT_EQ(present, 101u - 6u);  // samples 0..100 within the span less the 6 in the gap (0.2004 .. 0.2254 s)
  ASSERT_EQ(v.gaps.size(), 1u);
  EXPECT_NEAR(v.gaps[0].first, 0.1954, 1e-6);
  EXPECT_NEAR(v.gaps[0].second, 0.2304, 1e-6);
  // Rest: the 20 samples before t = 0, one run.
  ASSERT_EQ(v.rest.size(), 1u);
  EXPECT_EQ(v.rest[0].size(), 20u);
}

TEST(DropOutliers, DropsMarkerSwapsButNotAContactKink) {
  auto [clean, noisy] = ThrownStreams();
  // A touch-down: the height's slope flips at 0.3 s (a kink the motion has), and two marker swaps.
  for (std::size_t i = 0; i < noisy.size(); ++i) {
    const double t = noisy.t_s[i] - 100.0;
    if (t > 0.3) noisy.v[i].y() -= 4.0 * (t - 0.3);
  }
  noisy.v[123].x() += 1.2;
  noisy.v[377].z() -= 2.5;
  const std::size_t n = noisy.size();
  EXPECT_EQ(DropOutliers(noisy), 2u);
  EXPECT_EQ(noisy.size(), n - 2);
  for (const Eigen::Vector3d& e : Errors(noisy)) EXPECT_LT(std::abs(e.x()), 6e-3);
}

TEST(Resample, TakesAGridThatEndsOnTheLastStampByRounding) {
  // A stream ending at 1.126 s, a grid from 1.02 s at 1 ms: its last point 1.02 + 106 * 1e-3 is 1.1260000000000001.
  Stream s{"/hopper/body_pose",
           {1.02, 1.1, 1.126},
           {Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), Eigen::Vector3d::Zero()}};
  std::vector<double> grid;
  for (int i = 0; i <= 106; ++i) grid.push_back(1.02 + static_cast<double>(i) * 1e-3);
  ASSERT_GT(grid.back(), 1.126);
  EXPECT_NO_THROW(Resample(s, grid, "edge.bag"));
  grid.back() += 1e-6;  // a real overshoot is still refused
  EXPECT_THROW(Resample(s, grid, "edge.bag"), core::InvalidArgument);
}

// The diagnosis on concealed cases delivered through one realism layer each: what was right on ideal recordings
// stays right, and a case with nothing hidden passes the noise test.
struct RealismCase {
  std::string name;
  std::string layers;
};

class RealismCaseTest : public ::testing::TestWithParam<RealismCase> {};

TEST_P(RealismCaseTest, IsDiagnosedAsOnIdealRecordings) {
  const bool robot = IsHopCase(GetParam().name);
  ConcealedCase c =
      MakeConcealedCase(GetParam().name, Model(robot ? LoadModelFile(kRobotConfig) : LoadModelFile(kPlateConfig)));
  c.realism = ParseRealism(GetParam().layers);
  std::vector<AlignedTrial> trials;
  if (robot) {
    for (const HopRecording& r : RecordHopCase(c)) {
      for (AlignedTrial& a : AlignHops(r, 1e-3)) trials.push_back(std::move(a));
    }
  } else {
    for (const PlateRecording& r : RecordCase(c)) trials.push_back(Align(r, 1e-3));
  }
  DiagnosisOptions o;
  o.bootstrap = 0;
  const auto t0 = std::chrono::steady_clock::now();
  const Diagnosis d = Diagnose(trials, c.model, o);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ measure  ] %s under %s: verdict %s (expected %s) in %.1f s; final noise test %s (%.2f noise units)\n",
              c.name.c_str(), GetParam().layers.c_str(), d.verdict.c_str(), c.expected_verdict.c_str(), seconds,
              d.final_test.passes ? "passes" : "fails", d.final_test.size_overall);
  for (const MissingTerm& m : d.missing_physics) std::printf("[ measure  ]   found %s\n", m.term.c_str());
  EXPECT_EQ(d.verdict, c.expected_verdict);
  if (c.expected_verdict == "missing_physics") {
    ASSERT_FALSE(d.missing_physics.empty());
    for (const MissingTerm& m : d.missing_physics) EXPECT_EQ(FamilyOf(m.term), c.expected_family) << m.term;
  } else {
    EXPECT_TRUE(d.missing_physics.empty());
    EXPECT_TRUE(d.final_test.passes) << "a verdict that nothing is missing must pass the noise test";
  }
}

// One case per layer (each diagnosis 15-40 s on 2 cores); GH_ALL_CASES=1 adds the null cases under every layer.
std::vector<RealismCase> RealismCases() {
  std::vector<RealismCase> cases{{"robot_consistent", "filtered"},
                                 {"consistent", "occlusion"},
                                 {"robot_consistent", "phase"},
                                 {"parameters_only", "rate"},
                                 {"viscous_damping", "outliers"}};
  if (gh_test::AllConcealedCases()) {
    for (const char* layer : {"filtered", "occlusion", "phase", "rate", "outliers"}) {
      cases.push_back({"consistent", layer});
      cases.push_back({"robot_parameters_only", layer});
    }
  }
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Diagnosis, RealismCaseTest, ::testing::ValuesIn(RealismCases()), [](const auto& info) {
  return info.param.name + "_" + info.param.layers + "_" + std::to_string(info.index);
});

}  // namespace
}  // namespace granular_hopper::diagnosis
