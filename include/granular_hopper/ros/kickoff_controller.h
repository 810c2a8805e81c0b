// The kick-off controller node: publishes one KickoffProfile built from its parameters (defaults: the paper's
// 500 N, 0.1 s half sine at 60 deg). Any other controller can take its place by publishing on the same topic.
#pragma once

#include <cstdint>

#include <ros/ros.h>

#include <granular_hopper/KickoffProfile.h>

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
  /// Waits for sim time and a subscriber, publishes (latched), then spins until shutdown.
  void Run();

 private:
  ros::NodeHandle nh_;
  KickoffControllerOptions options_;
  ros::Publisher pub_;
};

}  // namespace granular_hopper_ros
