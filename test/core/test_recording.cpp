// Recorded trials: validation names source, topic and time; the drive's onset removes a clock offset; resampling.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "../test_util.h"
#include "granular_hopper/diagnosis/recording.h"

namespace granular_hopper::diagnosis {
namespace {

using gh_test::ErrorOf;

// A half-sine drive of 500 N over 0.1 s recorded at 1 kHz from 5 ms before its onset, on a clock offset by
// `offset`; the plate sinks along z as z(t) = -t^2 (a smooth stand-in).
PlateRecording HalfSineRecording(double offset, double onset_in_samples = 5.0) {
  PlateRecording r;
  r.source = "test.bag";
  r.command_N.topic = "/plate/command";
  r.position_m.topic = "/plate/pose";
  for (int i = 0; i < 150; ++i) {
    const double t = (i - onset_in_samples) * 1e-3;
    const double f = t > 0.0 && t < 0.1 ? 500.0 * std::sin(M_PI * t / 0.1) : 0.0;
    r.command_N.t_s.push_back(offset + t);
    r.command_N.v.emplace_back(0.0, 0.0, -f);
    r.position_m.t_s.push_back(offset + t);
    r.position_m.v.emplace_back(0.0, 0.0, t > 0.0 ? -t * t : 0.0);
  }
  return r;
}

TEST(Recording, BadStreamsAreNamedWithTopicAndTime) {
  PlateRecording r = HalfSineRecording(10.0);
  r.position_m.t_s[40] = r.position_m.t_s[38];
  std::string e = ErrorOf([&] { Align(r, 1e-3); });
  EXPECT_NE(e.find("'test.bag' /plate/pose at t = 10.033 s: the stamp goes backwards"), std::string::npos) << e;
  r = HalfSineRecording(10.0);
  r.command_N.v[60].x() = std::numeric_limits<double>::quiet_NaN();
  e = ErrorOf([&] { Align(r, 1e-3); });
  EXPECT_NE(e.find("'test.bag' /plate/command at t = 10.055 s: value (nan, 0, "), std::string::npos) << e;
  r = HalfSineRecording(10.0);
  r.position_m.t_s.resize(3);
  r.position_m.v.resize(3);
  e = ErrorOf([&] { Align(r, 1e-3); });
  EXPECT_NE(e.find("/plate/pose has 3 samples; at least 10 are needed"), std::string::npos) << e;
  // A pose that stops before the drive starts.
  r = HalfSineRecording(10.0);
  r.position_m.t_s.resize(4);
  r.position_m.v.resize(4);
  e = ErrorOf([&] { Align(r, 1e-3, 3); });
  EXPECT_NE(e.find("a stream ends at 9.998 s, not after the drive's onset at 10 s"), std::string::npos) << e;
  // A recording that starts after the drive is on cannot be aligned.
  r = HalfSineRecording(10.0, -3.0);
  e = ErrorOf([&] { Align(r, 1e-3); });
  EXPECT_NE(e.find("the drive is already on at the first sample"), std::string::npos) << e;
}

TEST(Recording, OnsetRemovesTheClockOffsetAndTheGridStartsThere) {
  for (double offset : {0.0, 123.456, 1.7e9}) {
    const AlignedTrial a = Align(HalfSineRecording(offset), 5e-4);
    // The onset is the last sample before the force rises: the recorded t = 0, to the clock's rounding.
    EXPECT_NEAR(a.clock_offset_s, offset, 1e-6 * (1.0 + std::abs(offset) * 1e-9));
    EXPECT_EQ(a.t_s.front(), 0.0);
    EXPECT_NEAR(a.t_s[1], 5e-4, 1e-15);
    // 144 ms recorded after the onset at 0.5 ms.
    EXPECT_EQ(a.t_s.size(), 289u);
    // Linear interpolation: exact on the samples, the mean between them.
    EXPECT_NEAR(a.command_N[100].z(), -500.0 * std::sin(M_PI * 0.05 / 0.1), 1e-6);
    const double mid = -0.5 * (500.0 * std::sin(M_PI * 0.050 / 0.1) + 500.0 * std::sin(M_PI * 0.051 / 0.1));
    // Stamps of an epoch clock as doubles keep about 0.2 us, which moves the interpolated force by ~1e-4 N here.
    EXPECT_NEAR(a.command_N[101].z(), mid, 1e-3);
    EXPECT_FALSE(a.terrain_N.has_value());
  }
}

TEST(Recording, ResampleRefusesTimesOutsideTheRecording) {
  const PlateRecording r = HalfSineRecording(0.0);
  const std::string e = ErrorOf([&] { Resample(r.position_m, {0.2}, r.source); });
  EXPECT_NE(e.find("t = 0.2 s is outside the recorded span [-0.005, 0.144] s"), std::string::npos) << e;
  EXPECT_NE(ErrorOf([&] { Align(r, 0.0); }).find("alignment grid step = 0 s"), std::string::npos);
}

TEST(Recording, ResampleTakesTheNewestOfSamplesAtOneStamp) {
  // A standing robot and the released one published at the release's stamp: the grid reads the released one.
  const Stream s{"/joint_states hip", {0.0, 1.0, 1.0, 2.0}, {{5.0, 0, 0}, {6.0, 0, 0}, {8.0, 0, 0}, {10.0, 0, 0}}};
  const std::vector<Eigen::Vector3d> v = Resample(s, {0.0, 0.5, 1.0, 1.5, 2.0}, "test");
  EXPECT_EQ(v[0].x(), 5.0);
  EXPECT_EQ(v[1].x(), 5.5);
  EXPECT_EQ(v[2].x(), 8.0);
  EXPECT_EQ(v[3].x(), 9.0);
  EXPECT_EQ(v[4].x(), 10.0);
}

}  // namespace
}  // namespace granular_hopper::diagnosis
