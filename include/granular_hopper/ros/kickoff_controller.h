// The kick-off controller node: publishes one KickoffProfile built from its parameters (defaults: the paper's
// 500 N, 0.1 s half sine at 60 deg). Any other controller can take its place by publishing on the same topic.
#pragma once

#include <cstdint>

#include <ros/ros.h>

#include <granular_hopper/KickoffProfile.h>
#include <granular_hopper/KickoffResult.h>

#include "granular_hopper/core/kickoff_profile.h"

namespace granular_hopper_ros {

namespace core = granular_hopper::core;

struct KickoffControllerOptions {
  granular_hopper::core::KickoffProfile profile =
      granular_hopper::core::PaperProfile(granular_hopper::core::DegToRad(60.0));
  double delay_s = 0.0;    // sim time to wait after the first subscriber connects
  std::uint8_t drive = 0;  // KickoffProfile::DRIVE_*: default, force profile or (robot) spring release
};

/// ~angle_deg (0, 90], ~f_max [N], ~t_end [s], optional ~times/~forces, ~drive (default | profile | spring); throws
/// core::InvalidArgument naming them.
KickoffControllerOptions ReadKickoffControllerOptions(const ros::NodeHandle& pnh);

class KickoffController {
 public:
  KickoffController(ros::NodeHandle nh, KickoffControllerOptions options);
  /// Waits for sim time and a subscriber, publishes (latched), then spins until shutdown, logging the simulator's
  /// answers on kickoff_result. Returns the exit code: 1 if the simulator refused the command or its trial failed.
  int Run();

 private:
  void OnResult(const granular_hopper::KickoffResult::ConstPtr& result);

  ros::NodeHandle nh_;
  KickoffControllerOptions options_;
  ros::Publisher pub_;
  ros::Subscriber result_sub_;
  ros::Time sent_stamp_;
  bool sent_ = false, refused_ = false;
  int exit_code_ = 0;
};

}  // namespace granular_hopper_ros
