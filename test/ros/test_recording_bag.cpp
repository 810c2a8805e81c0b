// Reading recordings from bags: the simulator's own trial bags are valid input; missing topics are named.
#include <gtest/gtest.h>

#include <unistd.h>

#include <geometry_msgs/PoseStamped.h>
#include <granular_hopper/KickoffProfile.h>
#include <rosbag/bag.h>
#include <sensor_msgs/JointState.h>
#include <cstdio>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/ros/conversions.h"
#include "granular_hopper/ros/recording_bag.h"
#include "granular_hopper/ros/trial_bag.h"

namespace granular_hopper_ros {
namespace {

std::string TempBag(const std::string& name) {
  return "/tmp/granular_hopper_test_" + std::to_string(::getpid()) + "_" + name + ".bag";
}

// A bag holding one empty WrenchStamped on `topic`, at t = 1 s.
void WriteOneWrench(const std::string& path, const std::string& topic) {
  rosbag::Bag bag(path, rosbag::bagmode::Write);
  geometry_msgs::WrenchStamped w;
  w.header.stamp = ToRosTime(1000000000);
  bag.write(topic, w.header.stamp, w);
}

std::vector<core::PlateState> FakeTrial() {
  std::vector<core::PlateState> states;
  for (int i = 0; i <= 200; ++i) {
    core::PlateState s;
    s.t_s = i * 1e-3;
    s.drive_force_N = s.t_s < 0.1 ? 500.0 * std::sin(M_PI * s.t_s / 0.1) : 0.0;
    s.p_WPo_m = Eigen::Vector3d(0.5 * s.t_s, 0.0, -s.t_s);
    s.F_Po_W_N = Eigen::Vector3d(-0.1 * s.drive_force_N, 0.0, 0.8 * s.drive_force_N);
    states.push_back(s);
  }
  return states;
}

TEST(RecordingBag, AWrittenRecordingReadsBackExactly) {
  namespace diagnosis = granular_hopper::diagnosis;
  diagnosis::PlateRecording r;
  r.command_N.topic = "/plate/command";
  r.position_m.topic = "/plate/pose";
  r.terrain_N = diagnosis::Stream{"/plate/terrain_wrench", {}, {}};
  r.config_yaml = "backend: rom\n";
  for (int i = 0; i < 50; ++i) {
    const double t = 1000.0 + 1e-3 * i;  // microsecond stamps: a bag stores nanoseconds
    for (diagnosis::Stream* s : {&r.command_N, &r.position_m, &*r.terrain_N}) s->t_s.push_back(t);
    r.command_N.v.emplace_back(0.25 * i, 0.0, -1.5 * i);
    r.position_m.v.emplace_back(1e-4 * i, 0.0, -2e-4 * i);
    r.terrain_N->v.emplace_back(-0.1 * i, 0.0, 0.7 * i);
  }
  const std::string path = TempBag("round_trip");
  WritePlateRecording(path, r);
  const auto back = ReadPlateRecording(path);
  EXPECT_EQ(back.config_yaml, r.config_yaml);
  ASSERT_TRUE(back.terrain_N.has_value());
  for (const auto& [a, b] :
       {std::make_pair(&r.command_N, &back.command_N), std::make_pair(&r.position_m, &back.position_m),
        std::make_pair(&*r.terrain_N, &*back.terrain_N)}) {
    ASSERT_EQ(a->size(), b->size()) << a->topic;
    for (std::size_t i = 0; i < a->size(); ++i) {
      EXPECT_NEAR(a->t_s[i], b->t_s[i], 1e-9) << a->topic;
      EXPECT_EQ(a->v[i], b->v[i]) << a->topic;
    }
  }
  std::remove(path.c_str());
}

TEST(RecordingBag, AWrittenHopRecordingReadsBackWithEveryOptionalStream) {
  namespace diagnosis = granular_hopper::diagnosis;
  diagnosis::HopRecording r;
  r.body_pose = diagnosis::Stream{"/hopper/body_pose", {}, {}};
  r.leg_command_N.topic = "/hopper/leg_command";
  r.foot_pose = diagnosis::Stream{"/hopper/foot_pose", {}, {}};
  r.foot_wrench = diagnosis::Stream{"/hopper/foot_wrench", {}, {}};
  r.imu = diagnosis::Stream{"/hopper/imu", {}, {}};
  r.config_yaml = "backend: rom\n";
  diagnosis::HopKickoff k;
  k.t_s = 1000.01;
  k.angle_rad = 1.0;
  k.drive = diagnosis::HopKickoff::Drive::kSpring;
  r.kickoffs.push_back(k);
  for (int i = 0; i < 40; ++i) {
    const double t = 1000.0 + 1e-3 * i;
    for (diagnosis::Stream* s : {&*r.body_pose, &*r.foot_pose, &*r.foot_wrench, &*r.imu}) s->t_s.push_back(t);
    r.body_pose->v.emplace_back(1e-3 * i, 0.2 + 1e-3 * i, 0.01 * i);  // pitch nose-up, inside (-pi, pi]
    r.foot_pose->v.emplace_back(2e-4 * i, -1e-4 * i, -0.005 * i);
    r.foot_wrench->v.emplace_back(-3.0 * i, 10.0 * i, 0.1 * i);
    r.imu->v.emplace_back(0.5 * i, 9.81 + i, -0.2 * i);  // specific force x, z and pitch rate
  }
  for (const char* name : {"hip", "knee_joint"}) {
    diagnosis::Stream& j = r.joints[name];
    j.topic = "/joint_states";
    for (int i = 0; i < 40; ++i) j.t_s.push_back(1000.0 + 1e-3 * i), j.v.emplace_back(0.3 - 0.01 * i, 0.0, 0.0);
  }
  r.leg_command_N.t_s = {1000.015, 1000.025};
  r.leg_command_N.v = {{-300.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  const std::string path = TempBag("hop_round_trip");
  WriteHopRecording(path, r);
  ASSERT_TRUE(IsHopRecording(path));
  const diagnosis::HopRecording back = ReadHopRecording(path);
  EXPECT_EQ(back.config_yaml, r.config_yaml);
  ASSERT_EQ(back.kickoffs.size(), 1u);
  EXPECT_NEAR(back.kickoffs[0].t_s, k.t_s, 1e-9);
  EXPECT_EQ(back.kickoffs[0].angle_rad, k.angle_rad);
  ASSERT_TRUE(back.body_pose && back.foot_pose && back.foot_wrench && back.imu);
  ASSERT_EQ(back.joints.size(), 2u);
  for (const auto& [a, b] :
       {std::make_pair(&*r.body_pose, &*back.body_pose), std::make_pair(&*r.foot_pose, &*back.foot_pose),
        std::make_pair(&*r.foot_wrench, &*back.foot_wrench), std::make_pair(&*r.imu, &*back.imu),
        std::make_pair(&r.leg_command_N, &back.leg_command_N),
        std::make_pair(&r.joints.at("hip"), &back.joints.at("hip")),
        std::make_pair(&r.joints.at("knee_joint"), &back.joints.at("knee_joint"))}) {
    ASSERT_EQ(a->size(), b->size()) << a->topic;
    for (std::size_t i = 0; i < a->size(); ++i) {
      EXPECT_NEAR(a->t_s[i], b->t_s[i], 1e-9) << a->topic;
      EXPECT_LT((a->v[i] - b->v[i]).norm(), 1e-12) << a->topic << " sample " << i;
    }
  }
  // A rover with its IMU alone: no body pose written, none read back, and the IMU is all there is of the motion.
  r.body_pose.reset();
  r.foot_pose.reset();
  WriteHopRecording(path, r);
  const diagnosis::HopRecording imu_only = ReadHopRecording(path);
  EXPECT_FALSE(imu_only.body_pose || imu_only.foot_pose);
  ASSERT_TRUE(imu_only.imu);
  EXPECT_EQ(imu_only.imu->size(), r.imu->size());
  EXPECT_EQ(imu_only.config_yaml, r.config_yaml);  // written at the IMU's first stamp
  // Without the IMU too, the refusal names both streams that could have carried the motion.
  r.imu.reset();
  WriteHopRecording(path, r);
  try {
    ReadHopRecording(path);
    ADD_FAILURE() << "a hop bag with neither the body's pose nor an IMU must be refused";
  } catch (const granular_hopper::core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("neither /hopper/body_pose nor /hopper/imu"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

TEST(RecordingBag, JointStatesWithoutPositionsAreSkippedAndAMismatchIsNamed) {
  const std::string path = TempBag("joint_states");
  auto write = [&](std::vector<double> positions) {
    rosbag::Bag bag(path, rosbag::bagmode::Write);
    geometry_msgs::PoseStamped p;
    p.header.stamp = ToRosTime(1000000000);
    p.pose.orientation.w = 1.0;
    bag.write("/hopper/body_pose", p.header.stamp, p);
    granular_hopper::KickoffProfile k;
    k.angle = 1.0;
    bag.write("/kickoff", p.header.stamp, k);
    sensor_msgs::JointState j;
    j.header.stamp = p.header.stamp;
    j.name = {"hip", "knee_joint"};
    j.position = positions;
    j.velocity = {0.1, 0.2};
    bag.write("/joint_states", j.header.stamp, j);
  };
  write({});
  EXPECT_TRUE(ReadHopRecording(path).joints.empty());
  write({0.3});
  try {
    ReadHopRecording(path);
    FAIL() << "two names and one position must be refused";
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("/joint_states at t = 1 s: 2 names but 1 positions"), std::string::npos)
        << e.what();
  }
  std::remove(path.c_str());
}

TEST(RecordingBag, ANegativeStampIsRefusedAndLeavesNoBag) {
  granular_hopper::diagnosis::PlateRecording r;
  r.command_N = {"/plate/command", {-1.0, 0.0}, {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}};
  r.position_m = {"/plate/pose", {0.0, 1.0}, {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}};
  const std::string path = TempBag("negative");
  try {
    WritePlateRecording(path, r);
    FAIL() << "accepted";
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("/plate/command"), std::string::npos) << e.what();
  }
  EXPECT_NE(::access(path.c_str(), F_OK), 0);
  EXPECT_NE(::access((path + ".active").c_str(), F_OK), 0);
  // A stamp of exactly 0 is refused up front too: rosbag would throw half way through writing it.
  r.command_N.t_s = {0.0, 1.0};
  r.position_m.t_s = {0.5, 1.0};
  try {
    WritePlateRecording(path, r);
    FAIL() << "accepted a stamp of 0";
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("a bag holds no record at time 0"), std::string::npos) << e.what();
  }
  EXPECT_NE(::access(path.c_str(), F_OK), 0);
  EXPECT_NE(::access((path + ".active").c_str(), F_OK), 0);
}

TEST(RecordingBag, TheSimulatorsTrialBagReadsBackAndAlignsAtItsStart) {
  const std::string path = TempBag("trial");
  const auto profile = core::PaperProfile(core::DegToRad(60.0));
  WriteTrialBag(path, FakeTrial(), profile, "backend: rom\n", 42.0);
  const auto r = ReadPlateRecording(path);
  EXPECT_EQ(r.source, path);
  ASSERT_EQ(r.command_N.size(), 201u);
  ASSERT_TRUE(r.terrain_N.has_value());
  EXPECT_EQ(r.config_yaml, "backend: rom\n");
  EXPECT_NEAR(r.command_N.t_s[10], 42.010, 1e-9);
  EXPECT_NEAR(r.terrain_N->v[50].z(), 0.8 * 500.0, 1e-9);
  const auto a = granular_hopper::diagnosis::Align(r, 1e-3);
  EXPECT_NEAR(a.clock_offset_s, 42.0, 1e-9);
  EXPECT_NEAR(a.position_m[100].z(), -0.1, 1e-9);
  std::remove(path.c_str());
}

TEST(RecordingBag, AMissingRequiredTopicOrAnUnreadableBagIsNamed) {
  const std::string path = TempBag("no_pose");
  WriteOneWrench(path, "/plate/command");
  try {
    ReadPlateRecording(path);
    FAIL();
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("recording '" + path + "' has no /plate/pose"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
  try {
    ReadPlateRecording("/nonexistent/x.bag");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot read recording bag '/nonexistent/x.bag'"), std::string::npos);
  }
}

TEST(RecordingBag, AWrongMessageTypeOnARequiredTopicIsNamed) {
  const std::string path = TempBag("wrong_type");
  WriteOneWrench(path, "/plate/pose");  // a wrench where the pose belongs
  try {
    ReadPlateRecording(path);
    FAIL();
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(
        std::string(e.what()).find("/plate/pose (geometry_msgs/WrenchStamped, expected geometry_msgs/PoseStamped)"),
        std::string::npos)
        << e.what();
  }
  std::remove(path.c_str());
}

}  // namespace
}  // namespace granular_hopper_ros
