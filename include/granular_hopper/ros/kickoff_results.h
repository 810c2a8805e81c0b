// The simulator's answer to each kick-off command on /kickoff_result (granular_hopper/KickoffResult): accepted with
// its place in the queue or refused with the field and the reason, then started, finished or failed. The plate and
// the robot simulators answer alike, so a controller can wait on the topic instead of reading the log.
#pragma once

#include <cstdint>
#include <string>

#include <ros/ros.h>

#include <granular_hopper/KickoffProfile.h>
#include <granular_hopper/KickoffResult.h>

#include "granular_hopper/ros/bag_writer.h"

namespace granular_hopper_ros {

/// The command field a refusal's message is about ("f_max", "t_end", "angle", "drive", "times", "forces"), or "" when
/// it names none. The core's kick-off checks start their messages with "kick-off <field>".
std::string KickoffFieldOf(const std::string& message);

class KickoffResults {
 public:
  /// Advertises kickoff_result in nh's namespace; every answer is also written to bag when there is one.
  KickoffResults(ros::NodeHandle& nh, BagWriter* bag);

  void Accepted(const granular_hopper::KickoffProfile& command, std::uint32_t queued_ahead, const ros::Time& stamp);
  void Refused(const granular_hopper::KickoffProfile& command, const std::string& reason, const ros::Time& stamp);
  void Started(const granular_hopper::KickoffProfile& command, std::uint32_t trial, const ros::Time& stamp);
  void Finished(const granular_hopper::KickoffProfile& command, std::uint32_t trial, const std::string& summary,
                const ros::Time& stamp);
  void Failed(const granular_hopper::KickoffProfile& command, std::uint32_t trial, const std::string& reason,
              const ros::Time& stamp);

 private:
  void Publish(const granular_hopper::KickoffProfile& command, std::uint8_t status, std::uint32_t trial,
               std::uint32_t queued_ahead, const std::string& reason, const ros::Time& stamp);

  ros::Publisher pub_;
  BagWriter* bag_;
};

}  // namespace granular_hopper_ros
