// The diagnosis of robot hops: recordings aligned on each hop's release, re-simulated through the robot ROM, and the
// concealed robot cases diagnosed right (the term named, no false discovery, the held-out error lowered).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "../test_util.h"
#include "granular_hopper/core/errors.h"
#include "granular_hopper/diagnosis/concealed.h"
#include "granular_hopper/diagnosis/diagnose.h"
#include "granular_hopper/diagnosis/discovery.h"
#include "granular_hopper/diagnosis/recalibrate.h"

namespace granular_hopper::diagnosis {
namespace {

const std::string kRobotConfig = std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/config/robot_rom.yaml";
const std::string kPlateConfig = std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/config/plate_rom.yaml";

RobotScenario Robot() { return LoadRobotScenarioFile(kRobotConfig); }

// A noise-free hop at 60 deg with every stream (foot pose and wrench, IMU, joints), standing 50 ms before its release
// at t = 12 s.
HopRecording CleanHop(const RobotScenario& sc, double angle_deg = 60.0, double offset_s = 12.0) {
  RecordOptions o;
  o.offset_s = offset_s;
  o.pre_samples = 50;
  o.with_terrain = true;
  o.with_imu = true;
  o.with_joints = true;
  return SimulateHopRecording(sc, {angle_deg, 0.0, 0.0}, o, "clean.bag");
}

TEST(AlignHops, PutsTheReleaseAtZeroAndEndsAtTouchdown) {
  const HopRecording r = CleanHop(Robot());
  const std::vector<AlignedTrial> hops = AlignHops(r, 1e-3, 10, HUGE_VAL);
  ASSERT_EQ(hops.size(), 1u);
  const AlignedTrial& a = hops.front();
  ASSERT_TRUE(a.hop.has_value());
  EXPECT_NEAR(a.clock_offset_s, 12.0, 1e-12);
  EXPECT_EQ(a.t_s.front(), 0.0);
  // The recording ends at touch-down: the grid does not run past it.
  EXPECT_LE(a.t_s.back(), r.body_pose->t_s.back() - 12.0 + 1e-9);
  EXPECT_GT(a.t_s.back(), 0.2);                                      // a hop of several hundred ms
  EXPECT_NEAR(a.hop->body_x0_m, r.body_pose->v.front().x(), 1e-12);  // stood still before the release
  EXPECT_TRUE(a.hop->foot && a.hop->foot_wrench);
}

TEST(AlignHops, KeepsTheFlightItIsToldToAfterTakeoff) {
  const HopRecording r = CleanHop(Robot());
  const AlignedTrial whole = AlignHops(r, 1e-3, 10, HUGE_VAL).front();
  const AlignedTrial kept = AlignHops(r, 1e-3).front();
  const std::size_t takeoff = TakeoffIndex(whole.t_s, whole.hop->body);
  ASSERT_GT(takeoff, 10u);
  EXPECT_EQ(kept.t_s.size(), takeoff + 1 + 100);  // 0.1 s at 1 ms
  EXPECT_LT(kept.t_s.size(), whole.t_s.size());
  EXPECT_EQ(kept.hop->body.size(), kept.t_s.size());
  EXPECT_EQ(kept.hop->foot->size(), kept.t_s.size());
  // A recording's phases: the take-off ~25 ms after the release, the rest flight (no apex in 0.1 s: no landing).
  const std::vector<Phase> p = MakeDataset({kept}).trials.front().phase;
  EXPECT_EQ(p.back(), Phase::kFlight);
  EXPECT_NEAR(whole.t_s[takeoff], 0.025, 0.01);
}

TEST(AlignHops, SplitsARecordingOfSeveralHopsAtTheirKickoffs) {
  const RobotScenario sc = Robot();
  HopRecording a = CleanHop(sc, 60.0, 12.0);
  const HopRecording b = CleanHop(sc, 45.0, 20.0);
  a.kickoffs.push_back(b.kickoffs.front());
  for (std::size_t i = 0; i < b.body_pose->size(); ++i) {
    a.body_pose->t_s.push_back(b.body_pose->t_s[i]);
    a.body_pose->v.push_back(b.body_pose->v[i]);
  }
  a.foot_pose.reset();
  a.foot_wrench.reset();
  a.imu.reset();
  a.joints.clear();
  const std::vector<AlignedTrial> hops = AlignHops(a, 1e-3);
  ASSERT_EQ(hops.size(), 2u);
  EXPECT_EQ(hops[0].source, "clean.bag#1");
  EXPECT_EQ(hops[1].source, "clean.bag#2");
  EXPECT_NEAR(hops[1].clock_offset_s, 20.0, 1e-12);
  EXPECT_NEAR(hops[1].hop->kickoff.angle_rad, core::DegToRad(45.0), 1e-12);
  // The first hop's grid ends at its touch-down, before the second hop's standing samples.
  EXPECT_LT(hops[0].t_s.back(), 8.0);
}

TEST(AlignHops, RefusesWhatCannotBeAligned) {
  const HopRecording r = CleanHop(Robot());
  HopRecording none = r;
  none.kickoffs.clear();
  EXPECT_THROW(AlignHops(none, 1e-3), core::InvalidArgument);
  HopRecording late = r;
  late.kickoffs.front().t_s = r.body_pose->t_s.front() - 1.0;  // released before the pose was recorded
  try {
    AlignHops(late, 1e-3);
    FAIL() << "a release before the pose starts must be refused";
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("after the release"), std::string::npos) << e.what();
  }
  HopRecording twice = r;
  twice.kickoffs.push_back(r.kickoffs.front());
  EXPECT_THROW(AlignHops(twice, 1e-3), core::InvalidArgument);
  HopRecording nan = r;
  nan.body_pose->v[60].y() = std::nan("");
  EXPECT_THROW(AlignHops(nan, 1e-3), core::InvalidArgument);
  // Joints recorded, but not the one the model's leg turns at: named, with those there are.
  try {
    AlignHops(r, 1e-3, 10, kDefaultFlightS, "leg_pivot");
    FAIL() << "joints without the model's leg joint must be refused";
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("/joint_states has no joint 'leg_pivot'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("hip"), std::string::npos) << e.what();
  }
}

TEST(DeadReckonBody, ARobotStandingTiltedOnAnotherPlanetStaysWhereItStood) {
  // Mars' gravity, the body pitched 0.2 rad nose-up: the IMU reads (g sin, g cos) and no rate, for 0.3 s.
  const double g = 3.71, pitch = 0.2;
  Stream imu{"/hopper/imu", {}, {}};
  for (int i = 0; i <= 300; ++i)
    imu.t_s.push_back(5.0 + 1e-3 * i), imu.v.emplace_back(g * std::sin(pitch), g * std::cos(pitch), 0.0);
  const Stream path = DeadReckonBody(imu, 5.1, "still.bag");
  ASSERT_EQ(path.size(), 201u);  // from the release's sample on
  EXPECT_NEAR(path.t_s.front(), 5.1, 1e-12);
  for (const Eigen::Vector3d& p : path.v) {
    EXPECT_NEAR(p.x(), 0.0, 1e-12);
    EXPECT_NEAR(p.y(), 0.0, 1e-12);
    EXPECT_NEAR(p.z(), pitch, 1e-12);
  }
  // An IMU that starts after the release has not seen the robot stand: refused, naming the stream.
  const std::string e = gh_test::ErrorOf([&] { DeadReckonBody(imu, 4.9, "still.bag"); });
  EXPECT_NE(e.find("/hopper/imu"), std::string::npos) << e;
  EXPECT_NE(e.find("no sample at or before the release"), std::string::npos) << e;
}

TEST(DeadReckonBody, FollowsTheSimulatedBodyThroughAHopFromItsImuAlone) {
  const HopRecording r = CleanHop(Robot());
  const double t0 = r.kickoffs.front().t_s;
  const Stream path = DeadReckonBody(*r.imu, t0, r.source);
  const Stream& body = *r.body_pose;
  std::size_t i0 = 0;
  while (body.t_s[i0] < t0 - 1e-12) ++i0;
  ASSERT_EQ(path.size(), body.size() - i0);
  double worst_xz = 0.0, worst_pitch = 0.0;
  for (std::size_t i = 0; i < path.size(); ++i) {
    const Eigen::Vector3d d = body.v[i0 + i] - body.v[i0];
    worst_xz = std::max({worst_xz, std::abs(path.v[i].x() - d.x()), std::abs(path.v[i].y() - d.y())});
    worst_pitch = std::max(worst_pitch, std::abs(path.v[i].z() - body.v[i0 + i].z()));
  }
  std::printf("[ measure  ] IMU dead-reckoned over %.3f s: largest error %.3g m in x or z, %.3g rad in pitch\n",
              path.t_s.back() - t0, worst_xz, worst_pitch);
  // A hop of ~0.3 s and ~0.1 m: the 1 ms IMU's own quadrature leaves a few millimetres at most.
  EXPECT_LT(worst_xz, 5e-3);
  EXPECT_LT(worst_pitch, 5e-3);
}

TEST(AlignHops, AnImuAloneGivesTheHopsPhasesAndOnlyItsOwnChannels) {
  const HopRecording r = CleanHop(Robot());
  HopRecording imu_only = r;
  imu_only.body_pose.reset();
  imu_only.foot_pose.reset();
  imu_only.foot_wrench.reset();
  imu_only.joints.clear();
  const AlignedTrial with_pose = AlignHops(r, 1e-3).front();
  const AlignedTrial a = AlignHops(imu_only, 1e-3).front();
  ASSERT_TRUE(a.hop && a.hop->imu);
  EXPECT_FALSE(a.hop->body_recorded);
  // The take-off from the IMU's path is the recorded body's, to a sample or two.
  const std::size_t k_pose = TakeoffIndex(with_pose.t_s, with_pose.hop->body);
  const std::size_t k_imu = TakeoffIndex(a.t_s, a.hop->body);
  EXPECT_LE(std::max(k_pose, k_imu) - std::min(k_pose, k_imu), 2u);
  const TrialData t = MakeDataset({a}).trials.front();
  ASSERT_EQ(t.ids.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(std::string(ChannelTable(true)[t.ids[k]].name).rfind("imu_", 0), 0u);
  // The model's re-simulation of its own IMU-only recording reproduces it.
  const Resimulation sim = Resimulate(t, Model(Robot()));
  ASSERT_EQ(sim.channels.size(), 3u);
  for (std::size_t c = 0; c < 3; ++c) {
    const auto [lo, hi] = std::minmax_element(t.channels[c].begin(), t.channels[c].end());
    double worst = 0.0;
    for (std::size_t i = 0; i < t.channels[c].size(); ++i)
      worst = std::max(worst, std::abs(t.channels[c][i] - sim.channels[c][i]));
    EXPECT_LE(worst, 1e-9 * std::max(1.0, *hi - *lo)) << ChannelTable(true)[t.ids[c]].name;
  }
  // Neither a pose nor an IMU: no motion, and the refusal names both.
  imu_only.imu.reset();
  const std::string e = gh_test::ErrorOf([&] { AlignHops(imu_only, 1e-3); });
  EXPECT_NE(e.find("neither /hopper/body_pose nor /hopper/imu"), std::string::npos) << e;
}

TEST(Resimulate, AHopRecordingOfTheModelItselfIsReproducedInEveryChannel) {
  const RobotScenario sc = Robot();
  const Dataset data = MakeDataset(AlignHops(CleanHop(sc), 1e-3));
  ASSERT_TRUE(data.robot);
  const TrialData& t = data.trials.front();
  EXPECT_EQ(t.ids.size(), ChannelTable(true).size());  // body, foot, wrench, IMU and joint: every channel
  const Resimulation sim = Resimulate(t, Model(sc));
  for (std::size_t c = 0; c < t.channels.size(); ++c) {
    const auto [lo, hi] = std::minmax_element(t.channels[c].begin(), t.channels[c].end());
    double worst = 0.0;
    for (std::size_t i = 0; i < t.samples(); ++i)
      worst = std::max(worst, std::abs(t.channels[c][i] - sim.channels[c][i]));
    std::printf("[ measure  ] %-16s range %.4g, largest |recorded - re-simulated| %.3g\n",
                ChannelTable(true)[t.ids[c]].name, *hi - *lo, worst);
    EXPECT_LE(worst, 1e-9 * std::max(1.0, *hi - *lo)) << ChannelTable(true)[t.ids[c]].name;
  }
  EXPECT_EQ(sim.phase, t.phase);
}

TEST(HopPhases, FollowStanceTakeoffFlightLanding) {
  const Dataset data = MakeDataset(AlignHops(CleanHop(Robot()), 1e-3, 10, HUGE_VAL));
  const std::vector<Phase>& p = data.trials.front().phase;
  EXPECT_EQ(p.front(), Phase::kStance);
  EXPECT_EQ(p.back(), Phase::kLanding);
  // Each phase is one contiguous run, in order.
  const std::vector<Phase> order{Phase::kStance, Phase::kTakeoff, Phase::kFlight, Phase::kLanding};
  std::size_t at = 0;
  for (Phase x : p) {
    while (at < order.size() && order[at] != x) ++at;
    ASSERT_LT(at, order.size()) << PhaseName(x) << " out of order";
  }
}

TEST(Discovery, AHopsFootForceResidualComesFromItsFootWrenchOrItsImu) {
  const RobotScenario sc = Robot();
  const Dataset data = MakeDataset(AlignHops(CleanHop(sc), 1e-3));
  const std::size_t samples = data.trials.front().samples();
  // Against its own model: no residual, in newtons, over both force components of every sample.
  const Discovery same = Discover(data, Model(sc), {"robot.spring.stiffness"});
  EXPECT_EQ(same.rows, 2 * samples);
  EXPECT_LT(same.residual_rms_N, 1e-9);
  // Against a bed with half the drag: a force residual of newtons.
  RobotScenario soft = sc;
  soft.terrain.inertial.drag_Ns2_per_m2 *= 0.5;
  EXPECT_GT(Discover(data, Model(soft), {"robot.spring.stiffness"}).residual_rms_N, 1.0);
  // Without the wrench, by inverse dynamics of the body from its IMU: the robot's mass times the acceleration
  // residual, nothing against its own model and newtons against the softer bed.
  HopRecording body = CleanHop(sc);
  body.foot_wrench.reset();
  const Dataset by_imu = MakeDataset(AlignHops(body, 1e-3));
  const Discovery imu_same = Discover(by_imu, Model(sc), {"robot.spring.stiffness"});
  EXPECT_EQ(imu_same.rows, 2 * samples);
  EXPECT_LT(imu_same.residual_rms_N, 1e-9);
  EXPECT_NE(imu_same.force_source.find("IMU"), std::string::npos) << imu_same.force_source;
  EXPECT_GT(Discover(by_imu, Model(soft), {"robot.spring.stiffness"}).residual_rms_N, 1.0);
  // With neither, the bed's force is not estimated: poses differentiated twice over a stance are mostly noise.
  body.imu.reset();
  EXPECT_EQ(Discover(MakeDataset(AlignHops(body, 1e-3)), Model(soft), {"robot.spring.stiffness"}).rows, 0u);
}

TEST(Resimulate, RefusesAModelOfTheOtherKind) {
  const Dataset hops = MakeDataset(AlignHops(CleanHop(Robot()), 1e-3));
  EXPECT_THROW(Resimulate(hops.trials.front(), Model(LoadPlateScenarioFile(kPlateConfig))), core::InvalidArgument);
  EXPECT_THROW(Diagnose(hops, Model(LoadPlateScenarioFile(kPlateConfig))), core::InvalidArgument);
}

TEST(MakeDataset, RefusesPlateTrialsAndHopsTogether) {
  std::vector<AlignedTrial> mixed = AlignHops(CleanHop(Robot()), 1e-3);
  const ConcealedCase plate = MakeConcealedCase("consistent", Model(LoadPlateScenarioFile(kPlateConfig)));
  mixed.push_back(Align(RecordCase(plate).front(), 1e-3));
  EXPECT_THROW(MakeDataset(mixed), core::InvalidArgument);
}

TEST(RobotParameters, AreReadWrittenAndRangeChecked) {
  Model m(Robot());
  EXPECT_EQ(GetRomParameter(m, "robot.spring.stiffness"), 25.0);
  SetRomParameter(m, "robot.spring.stiffness", 30.0);
  EXPECT_EQ(m.robot().spring.stiffness_Nm_per_rad, 30.0);
  EXPECT_THROW(SetRomParameter(m, "robot.spring.stiffness", 1e9), core::InvalidArgument);
  const std::vector<std::string> fit = FittableRomParameters(m);
  EXPECT_NE(std::find(fit.begin(), fit.end(), "robot.spring.stored_energy"), fit.end());
  EXPECT_NE(std::find(fit.begin(), fit.end(), "spring.stiffness"), fit.end());
  // A plate model has no robot parameters.
  Model plate(LoadPlateScenarioFile(kPlateConfig));
  EXPECT_THROW(GetRomParameter(plate, "robot.spring.stiffness"), core::InvalidArgument);
}

TEST(ConcealedHops, AreRobotCasesBuiltOnARobotScenario) {
  EXPECT_FALSE(HopCaseNames().empty());
  for (const std::string& n : HopCaseNames()) EXPECT_TRUE(IsHopCase(n)) << n;
  for (const std::string& n : ConcealedCaseNames()) EXPECT_FALSE(IsHopCase(n)) << n;
  EXPECT_THROW(MakeConcealedCase("robot_consistent", Model(LoadPlateScenarioFile(kPlateConfig))),
               core::InvalidArgument);
  EXPECT_THROW(MakeConcealedCase("consistent", Model(Robot())), core::InvalidArgument);
  // The hidden effect (or the recording fault) changes the recorded motion by more than the noise in at least one
  // channel of the body; the null cases change nothing.
  for (const std::string& n : HopCaseNames()) {
    const ConcealedCase c = MakeConcealedCase(n, Model(Robot()));
    const auto size = EffectSize(c);
    const double in_noise =
        std::max({size.at("body_x_m") / c.record.pose_sigma_m, size.at("body_z_m") / c.record.pose_sigma_m,
                  size.at("body_pitch_rad") / c.record.angle_sigma_rad});
    if (!c.hidden_term.empty() || !c.fault_kind.empty()) {
      EXPECT_GT(in_noise, 1.0) << n;
    } else {
      EXPECT_EQ(in_noise, 0.0) << n;
    }
  }
}

void Print(const ConcealedCase& c, const Diagnosis& d, double seconds) {
  const auto effect = EffectSize(c);
  std::printf(
      "[ measure  ] case %s (%s): verdict %s (expected %s%s%s) in %.1f s; effect RMS body x %.2f mm, z %.2f mm, "
      "pitch %.3f rad; pose noise %.2f mm\n",
      c.name.c_str(), c.group.c_str(), d.verdict.c_str(), c.expected_verdict.c_str(),
      c.expected_family.empty() ? "" : ", ", c.expected_family.c_str(), seconds, effect.at("body_x_m") * 1e3,
      effect.at("body_z_m") * 1e3, effect.at("body_pitch_rad"), c.record.pose_sigma_m * 1e3);
  for (const MissingTerm& m : d.missing_physics) {
    std::printf("[ measure  ]   found %s (%s)%s%s\n", m.term.c_str(), m.source.c_str(), m.formula.empty() ? "" : ": ",
                m.formula.c_str());
    for (const auto& [p, v] : m.parameters) {
      const double truth = c.truth_values.count(p) ? c.truth_values.at(p) : 0.0;
      std::printf("[ measure  ]     %s = %.4g (truth %.4g)\n", p.c_str(), v, truth);
    }
  }
  std::printf(
      "[ measure  ]   NRMSE train/held-out: baseline %.3e/%.3e recalibrated %.3e/%.3e augmented %.3e/%.3e; "
      "noise %.3e\n",
      d.baseline.train_nrmse, d.baseline.heldout_nrmse, d.recalibrated_fit.train_nrmse,
      d.recalibrated_fit.heldout_nrmse, d.augmented.train_nrmse, d.augmented.heldout_nrmse,
      d.noise_nrmse.empty() ? 0.0 : d.noise_nrmse.front());
  for (const std::string& line : d.reasoning) std::printf("[ measure  ]   > %s\n", line.c_str());
}

class ConcealedHopTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ConcealedHopTest, IsDiagnosedRight) {
  const ConcealedCase c = MakeConcealedCase(GetParam(), Model(Robot()));
  std::vector<AlignedTrial> hops;
  for (const HopRecording& r : RecordHopCase(c)) {
    for (AlignedTrial& a : AlignHops(r, 1e-3)) hops.push_back(std::move(a));
  }
  DiagnosisOptions o;
  o.bootstrap = 0;  // the intervals are not what this test checks
  const auto t0 = std::chrono::steady_clock::now();
  const Diagnosis d = Diagnose(hops, c.model, o);
  Print(c, d, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  EXPECT_EQ(d.verdict, c.expected_verdict);
  if (c.expected_verdict == "missing_physics") {
    ASSERT_FALSE(d.missing_physics.empty()) << "the verdict rests on an unexplained residual only";
    for (const MissingTerm& m : d.missing_physics) EXPECT_EQ(FamilyOf(m.term), c.expected_family) << m.term;
    EXPECT_LT(d.augmented.heldout_nrmse, d.recalibrated_fit.heldout_nrmse);
  } else {
    EXPECT_TRUE(d.missing_physics.empty());
    EXPECT_TRUE(d.final_test.passes) << "a verdict that nothing is missing must pass the noise test";
  }
  if (c.expected_verdict == "measurement") {
    ASSERT_FALSE(d.measurement.empty());
    EXPECT_EQ(d.measurement.front().kind, c.fault_kind);
    EXPECT_NEAR(d.measurement.front().estimate, c.fault_value, 1e-3);
    // No held-out score for a recording fault, and the JSON says why rather than a bare null.
    EXPECT_NE(d.augmented.heldout_note.find("recording fault"), std::string::npos) << d.augmented.heldout_note;
  }
  if (c.expected_verdict == "confounded") {
    for (const std::string& t : c.confounded_terms)
      EXPECT_NE(std::find(d.confounded_with.begin(), d.confounded_with.end(), t), d.confounded_with.end()) << t;
    // The hop proposed to separate them is one the two readings predict apart by more than the noise.
    EXPECT_GT(d.separating_trial.noise_ratio, 1.0);
  }
}

// A robot case takes 20-170 s to diagnose on 2 cores: by default one case of each group runs but the recording
// fault's and the terrain laws' (robot_one_angle finds the bed's damping): a robot-side effect, the null case with
// miscalibrated parameters, a rover's own sensors, one angle, a confounded design.
std::vector<std::string> CasesToRun() {
  if (gh_test::AllConcealedCases()) return HopCaseNames();
  return {"robot_linkage_friction", "robot_parameters_only", "robot_linkage_damping_onboard", "robot_one_angle",
          "robot_spring_hysteresis_confounded"};
}

INSTANTIATE_TEST_SUITE_P(Diagnosis, ConcealedHopTest, ::testing::ValuesIn(CasesToRun()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace granular_hopper::diagnosis
