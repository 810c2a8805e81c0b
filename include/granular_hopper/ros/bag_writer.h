// Writes a bag that is never left half-written under its final name.
//
// Messages go to "<path>.active"; Close() (or the destructor) writes the index and renames it to <path>, as
// rosbag record does. A node killed outright leaves only the .active file, which `rosbag reindex` can repair.
#pragma once

#include <memory>
#include <string>

#include <ros/time.h>
#include <rosbag/bag.h>

namespace granular_hopper_ros {

class BagWriter {
 public:
  /// Opens <path>.active for writing; throws std::runtime_error naming the path and the reason if it cannot.
  explicit BagWriter(const std::string& path);
  ~BagWriter();
  BagWriter(const BagWriter&) = delete;
  BagWriter& operator=(const BagWriter&) = delete;

  template <typename M>
  void Write(const std::string& topic, const ros::Time& time, const M& msg) {
    bag_->write(topic, time, msg);
    ++count_;
  }
  /// Finishes the bag and moves it to its final path. Safe to call twice.
  void Close();
  const std::string& path() const { return path_; }
  std::size_t count() const { return count_; }

 private:
  std::string path_;
  std::unique_ptr<rosbag::Bag> bag_;
  std::size_t count_ = 0;
  bool closed_ = false;
};

}  // namespace granular_hopper_ros
