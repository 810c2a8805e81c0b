#include <gtest/gtest.h>

#include <cmath>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/kickoff_profile.h"

namespace granular_hopper::core {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

TEST(KickoffProfile, HalfSineFollowsEquationOneAndIsZeroOutside) {
  const KickoffProfile p = KickoffProfile::HalfSine(500.0, 0.1, DegToRad(60.0));
  EXPECT_DOUBLE_EQ(p.Force(0.05), 500.0);
  EXPECT_NEAR(p.Force(0.025), 500.0 * std::sin(kPi / 4), 1e-12);
  EXPECT_NEAR(p.Force(0.1), 0.0, 1e-10);
  EXPECT_EQ(p.Force(-1e-9), 0.0);
  EXPECT_EQ(p.Force(0.1000001), 0.0);
  EXPECT_DOUBLE_EQ(p.PeakTime(), 0.05);
  EXPECT_DOUBLE_EQ(p.DriveEnd(), 0.1);
}

TEST(KickoffProfile, AxisPointsDownAndForward) {
  const Eigen::Vector3d d = KickoffProfile::HalfSine(1.0, 1.0, DegToRad(30.0)).Axis_W();
  EXPECT_NEAR(d.norm(), 1.0, 1e-15);
  EXPECT_NEAR(d.x(), std::cos(kPi / 6), 1e-15);
  EXPECT_NEAR(d.z(), -0.5, 1e-15);
  EXPECT_EQ(d.y(), 0.0);
}

TEST(KickoffProfile, NinetyDegreesIsAccepted) {
  EXPECT_EQ(DegToRad(90.0), kPi / 2);
  EXPECT_NO_THROW(KickoffProfile::HalfSine(500.0, 0.1, DegToRad(90.0)));
}

TEST(KickoffProfile, SampledInterpolatesLinearly) {
  const KickoffProfile p = KickoffProfile::Sampled({0.0, 0.01, 0.03}, {0.0, 100.0, 50.0}, 1.0);
  EXPECT_TRUE(p.IsSampled());
  EXPECT_DOUBLE_EQ(p.Force(0.005), 50.0);
  EXPECT_DOUBLE_EQ(p.Force(0.02), 75.0);
  EXPECT_DOUBLE_EQ(p.Force(0.03), 50.0);
  EXPECT_EQ(p.Force(0.031), 0.0);
  EXPECT_DOUBLE_EQ(p.PeakTime(), 0.01);
  EXPECT_DOUBLE_EQ(p.DriveEnd(), 0.03);
  EXPECT_DOUBLE_EQ(p.f_max_N(), 100.0);
}

TEST(KickoffProfile, BadValuesNameTheFieldAndRange) {
  EXPECT_NE(MessageOf([] { KickoffProfile::HalfSine(500.0, 0.0, 1.0); }).find("t_end = 0 s"), std::string::npos);
  EXPECT_NE(MessageOf([] { KickoffProfile::HalfSine(-1.0, 0.1, 1.0); }).find("f_max = -1 N"), std::string::npos);
  EXPECT_NE(MessageOf([] { KickoffProfile::HalfSine(std::nan(""), 0.1, 1.0); }).find("f_max = nan"), std::string::npos);
  const std::string angle = MessageOf([] { KickoffProfile::HalfSine(500.0, 0.1, DegToRad(95.0)); });
  EXPECT_NE(angle.find("angle"), std::string::npos);
  EXPECT_NE(angle.find("(0, 1.5707963267948966]"), std::string::npos) << angle;
  EXPECT_THROW(KickoffProfile::HalfSine(500.0, 0.1, 0.0), InvalidArgument);
  // Beyond any real rig: refused with the range, not run into garbage (or a trial that never ends).
  EXPECT_NE(MessageOf([] { KickoffProfile::HalfSine(1e300, 0.1, 1.0); }).find("expected [0, 10000] N"),
            std::string::npos);
  EXPECT_NE(MessageOf([] { KickoffProfile::HalfSine(500.0, 1e9, 1.0); })
                .find("t_end = 1e+09 s is out of range: "
                      "expected (0, 10] s"),
            std::string::npos);
  EXPECT_NE(MessageOf([] {
              KickoffProfile::Sampled({0.0, 0.1}, {0.0, 2e4}, 1.0);
            }).find("forces[1] = 20000 N"),
            std::string::npos);
  EXPECT_NO_THROW(KickoffProfile::HalfSine(kMaxKickForceN, kMaxKickDurationS, 1.0));
}

TEST(KickoffProfile, SampledRejectsMalformedArrays) {
  EXPECT_NE(MessageOf([] { KickoffProfile::Sampled({0.0, 0.1}, {1.0}, 1.0); }).find("must match"), std::string::npos);
  EXPECT_THROW(KickoffProfile::Sampled({0.0}, {1.0}, 1.0), InvalidArgument);
  EXPECT_NE(MessageOf([] {
              KickoffProfile::Sampled({0.0, 0.1, 0.1}, {1.0, 2.0, 3.0}, 1.0);
            }).find("times[2]"),
            std::string::npos);
  EXPECT_NE(MessageOf([] {
              KickoffProfile::Sampled({0.0, 0.1}, {1.0, -2.0}, 1.0);
            }).find("forces[1] = -2 N"),
            std::string::npos);
  EXPECT_THROW(KickoffProfile::Sampled({-0.1, 0.1}, {1.0, 2.0}, 1.0), InvalidArgument);
}

}  // namespace
}  // namespace granular_hopper::core

namespace granular_hopper::core {
namespace {

TEST(KickoffProfileSampled, TheHintedLookupIsBitIdenticalForwardAndBackward) {
  const auto p = KickoffProfile::Sampled({0.0, 0.01, 0.02, 0.05, 0.08}, {0.0, 100.0, 250.0, 40.0, 0.0}, DegToRad(60.0));
  std::size_t hint = 0;
  for (double t = -0.005; t < 0.09; t += 1e-4) EXPECT_EQ(p.Force(t, &hint), p.Force(t)) << t;
  for (double t : {0.08, 0.05, 0.0, 0.03, 0.01, 0.079, 0.0}) EXPECT_EQ(p.Force(t, &hint), p.Force(t)) << t;
}

}  // namespace
}  // namespace granular_hopper::core
