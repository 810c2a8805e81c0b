#include "granular_hopper/ros/kickoff_controller.h"

#include "granular_hopper/core/errors.h"
#include "granular_hopper/ros/conversions.h"
#include "granular_hopper/ros/params.h"

namespace granular_hopper_ros {

using core::Interval;

KickoffControllerOptions ReadKickoffControllerOptions(const ros::NodeHandle& pnh) {
  RejectUnknownParams(pnh, {"angle_deg", "f_max", "t_end", "times", "forces", "delay", "drive"});
  KickoffControllerOptions o;
  // Degrees here because people type them; the message carries radians (REP 103).
  const double angle_deg = GetDouble(pnh, "angle_deg", 60.0, Interval::OpenClosed(0.0, 90.0), "deg");
  const double f_max = GetDouble(pnh, "f_max", 500.0, Interval::NonNegative(), "N");
  const double t_end = GetDouble(pnh, "t_end", 0.1, Interval::Positive(), "s");
  const std::vector<double> times = GetDoubleList(pnh, "times");
  const std::vector<double> forces = GetDoubleList(pnh, "forces");
  o.delay_s = GetDouble(pnh, "delay", 0.0, Interval::Closed(0.0, 3600.0), "s");
  const std::string drive = GetString(pnh, "drive", "default", false);
  if (drive == "default") {
    o.drive = granular_hopper::KickoffProfile::DRIVE_DEFAULT;
  } else if (drive == "profile") {
    o.drive = granular_hopper::KickoffProfile::DRIVE_FORCE_PROFILE;
  } else if (drive == "spring") {
    o.drive = granular_hopper::KickoffProfile::DRIVE_SPRING;
  } else {
    throw core::ConfigError("parameter " + pnh.resolveName("drive") + " is '" + drive +
                            "'; expected default, profile or spring");
  }
  try {
    const double angle = core::DegToRad(angle_deg);
    o.profile = times.empty() && forces.empty() ? core::KickoffProfile::HalfSine(f_max, t_end, angle)
                                                : core::KickoffProfile::Sampled(times, forces, angle);
  } catch (const core::InvalidArgument& e) {
    throw core::ConfigError("parameters of " + pnh.getNamespace() + ": " + e.what());
  }
  return o;
}

KickoffController::KickoffController(ros::NodeHandle nh, KickoffControllerOptions options)
    : nh_(nh), options_(std::move(options)) {
  // Latched, so a simulator that connects late (or restarts) still gets the command.
  pub_ = nh_.advertise<granular_hopper::KickoffProfile>("kickoff", 1, /*latch=*/true);
}

void KickoffController::Run() {
  ros::Time::waitForValid();
  ros::WallTime last_note = ros::WallTime::now();
  while (ros::ok() && pub_.getNumSubscribers() == 0) {
    if ((ros::WallTime::now() - last_note).toSec() > 5.0) {
      ROS_INFO("kickoff_controller: waiting for a simulator to subscribe to %s", pub_.getTopic().c_str());
      last_note = ros::WallTime::now();
    }
    ros::WallDuration(0.01).sleep();
  }
  if (options_.delay_s > 0.0) ros::Duration(options_.delay_s).sleep();
  if (!ros::ok()) return;
  std_msgs::Header header;
  header.stamp = ros::Time::now();
  granular_hopper::KickoffProfile msg = ToMsg(options_.profile, header);
  msg.drive = options_.drive;
  pub_.publish(msg);
  if (options_.drive == granular_hopper::KickoffProfile::DRIVE_SPRING) {
    ROS_INFO("kickoff_controller: published kick-off on %s: spring release at %.1f deg", pub_.getTopic().c_str(),
             core::RadToDeg(options_.profile.angle_rad()));
    ros::spin();
    return;
  }
  ROS_INFO("kickoff_controller: published kick-off on %s: Fmax %.1f N, t_end %.3f s, angle %.1f deg%s",
           pub_.getTopic().c_str(), options_.profile.f_max_N(), options_.profile.DriveEnd(),
           core::RadToDeg(options_.profile.angle_rad()), options_.profile.IsSampled() ? " (sampled)" : "");
  ros::spin();
}

}  // namespace granular_hopper_ros
