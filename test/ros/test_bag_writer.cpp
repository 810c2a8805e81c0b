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
