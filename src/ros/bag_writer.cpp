#include "granular_hopper/ros/bag_writer.h"

#include <sys/stat.h>

#include <cstdio>
#include <stdexcept>

#include <rosbag/exceptions.h>

namespace granular_hopper_ros {

BagWriter::BagWriter(const std::string& path) : path_(path), bag_(std::make_unique<rosbag::Bag>()) {
  if (path.empty()) throw std::runtime_error("bag path is empty");
  // The final rename would fail only after the whole run; refuse now instead.
  struct stat st;
  if (::stat(path_.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
    throw std::runtime_error("cannot write bag '" + path_ + "': it is a directory");
  }
  try {
    bag_->open(path_ + ".active", rosbag::bagmode::Write);
  } catch (const rosbag::BagException& e) {
    throw std::runtime_error("cannot write bag '" + path_ + "': " + e.what());
  }
}

BagWriter::~BagWriter() {
  try {
    Close();
  } catch (...) {
    // A destructor must not throw; Close() reports through its own exceptions when called explicitly.
  }
}

void BagWriter::Close() {
  if (closed_) return;
  closed_ = true;
  bag_->close();
  if (std::rename((path_ + ".active").c_str(), path_.c_str()) != 0) {
    throw std::runtime_error("cannot move finished bag to '" + path_ + "' (left as " + path_ + ".active)");
  }
}

}  // namespace granular_hopper_ros
