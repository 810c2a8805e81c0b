// Writes a bag that is never left half-written under its final name.
//
// Messages go to "<path>.active"; Close() (or the destructor) writes the index and renames it to <path>, as
// rosbag record does. A node killed outright leaves only the .active file, which `rosbag reindex` repairs: rosbag
// keeps the open chunk in memory, so the writer closes a chunk (hands it to the file) at least every kSealPeriodS of
// message time and right after a message written sealed (the config, each command). A kill then loses at most the
// last 0.1 s of sim time, never the config or a command.
#pragma once

#include <cstdint>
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

  static constexpr double kSealPeriodS = 0.1;

  /// sealed: the message must survive a kill that comes right after it.
  template <typename M>
  void Write(const std::string& topic, const ros::Time& time, const M& msg, bool sealed = false) {
    const bool seal = sealed || !sealed_once_ || time < sealed_at_ || (time - sealed_at_).toSec() >= kSealPeriodS;
    if (seal) bag_->setChunkThreshold(0);  // the chunk closes after this message
    bag_->write(topic, time, msg);
    if (seal) {
      bag_->setChunkThreshold(kChunkThresholdBytes);
      sealed_at_ = time;
      sealed_once_ = true;
    }
    ++count_;
  }
  /// Finishes the bag and moves it to its final path. Safe to call twice.
  void Close();
  const std::string& path() const { return path_; }
  std::size_t count() const { return count_; }

 private:
  std::string path_;
  std::unique_ptr<rosbag::Bag> bag_;
  static constexpr std::uint32_t kChunkThresholdBytes = 768 * 1024;  // rosbag's default
  std::size_t count_ = 0;
  bool closed_ = false;
  ros::Time sealed_at_;
  bool sealed_once_ = false;
};

}  // namespace granular_hopper_ros
