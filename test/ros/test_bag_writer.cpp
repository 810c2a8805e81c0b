#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <std_msgs/String.h>

#include "granular_hopper/ros/bag_writer.h"

namespace granular_hopper_ros {
namespace {

bool Exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

std::string TempPath(const std::string& name) {
  return "/tmp/granular_hopper_test_" + std::to_string(::getpid()) + "_" + name;
}

TEST(BagWriter, WritesToActiveFileAndRenamesOnClose) {
  const std::string path = TempPath("a.bag");
  {
    BagWriter w(path);
    std_msgs::String m;
    m.data = "hello";
    w.Write("/x", ros::Time(1.5), m);
    EXPECT_TRUE(Exists(path + ".active"));
    EXPECT_FALSE(Exists(path));  // never half-written under the final name
    w.Close();
    EXPECT_EQ(w.count(), 1u);
  }
  EXPECT_TRUE(Exists(path));
  EXPECT_FALSE(Exists(path + ".active"));
  rosbag::Bag in(path, rosbag::bagmode::Read);
  int n = 0;
  for (const auto& mi : rosbag::View(in)) {
    EXPECT_EQ(mi.getTopic(), "/x");
    EXPECT_EQ(mi.instantiate<std_msgs::String>()->data, "hello");
    EXPECT_EQ(mi.getTime(), ros::Time(1.5));
    ++n;
  }
  EXPECT_EQ(n, 1);
  std::remove(path.c_str());
}

TEST(BagWriter, DestructorClosesTheBag) {
  const std::string path = TempPath("b.bag");
  { BagWriter w(path); }
  EXPECT_TRUE(Exists(path));
  std::remove(path.c_str());
}

TEST(BagWriter, UnwritablePathThrowsNamingIt) {
  try {
    BagWriter w("/nonexistent_dir_granular_hopper/x.bag");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir_granular_hopper/x.bag"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(Exists("/nonexistent_dir_granular_hopper/x.bag.active"));
  const std::string dir = TempPath("dir.bag");
  ASSERT_EQ(::mkdir(dir.c_str(), 0755), 0);
  EXPECT_THROW(BagWriter{dir}, std::runtime_error);
  EXPECT_FALSE(Exists(dir + ".active"));
  ::rmdir(dir.c_str());
}

}  // namespace
}  // namespace granular_hopper_ros

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/WrenchStamped.h>

#include "granular_hopper/ros/trial_bag.h"

namespace granular_hopper_ros {
namespace {

TEST(TrialBag, HoldsTheDiagnosisTopicsInTimeOrder) {
  const std::string path = TempPath("trial.bag");
  std::vector<core::PlateState> states(3);
  for (int k = 0; k < 3; ++k) {
    states[k].t_s = 0.001 * k;
    states[k].p_WPo_m = Eigen::Vector3d(0.001 * k, 0.0, -0.002 * k);
    states[k].drive_force_N = 100.0 * k;
    states[k].F_Po_W_N = Eigen::Vector3d(-1.0, 0.0, 50.0 * k);
  }
  const auto profile = core::PaperProfile(core::DegToRad(60.0));
  WriteTrialBag(path, states, profile, "backend: dem\n", 1.0);
  rosbag::Bag in(path, rosbag::bagmode::Read);
  std::vector<double> pose_t, cmd_x, wrench_z;
  int config = 0, kickoff = 0;
  for (const auto& m : rosbag::View(in)) {
    if (m.getTopic() == "/plate/pose") {
      const auto p = m.instantiate<geometry_msgs::PoseStamped>();
      pose_t.push_back(p->header.stamp.toSec());
      EXPECT_EQ(p->header.frame_id, "world");
    } else if (m.getTopic() == "/plate/command") {
      cmd_x.push_back(m.instantiate<geometry_msgs::WrenchStamped>()->wrench.force.x);
    } else if (m.getTopic() == "/plate/terrain_wrench") {
      wrench_z.push_back(m.instantiate<geometry_msgs::WrenchStamped>()->wrench.force.z);
    } else if (m.getTopic() == "/granular_hopper/config") {
      ++config;
    } else if (m.getTopic() == "/kickoff") {
      ++kickoff;
    }
  }
  EXPECT_EQ(config, 1);
  EXPECT_EQ(kickoff, 1);
  ASSERT_EQ(pose_t.size(), 3u);
  EXPECT_DOUBLE_EQ(pose_t[2], 1.002);
  ASSERT_EQ(cmd_x.size(), 3u);
  EXPECT_NEAR(cmd_x[2], 200.0 * 0.5, 1e-9);  // 200 N along (cos 60, 0, -sin 60)
  EXPECT_EQ(wrench_z, (std::vector<double>{0.0, 50.0, 100.0}));
  std::remove(path.c_str());
}

}  // namespace
}  // namespace granular_hopper_ros
