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
  result_sub_ = nh_.subscribe("kickoff_result", 100, &KickoffController::OnResult, this);
}

void KickoffController::OnResult(const granular_hopper::KickoffResult::ConstPtr& r) {
  using R = granular_hopper::KickoffResult;
  if (!sent_ || r->command.header.stamp != sent_stamp_) return;  // another controller's command
  switch (r->status) {
    case R::ACCEPTED:
      ROS_INFO("kickoff_controller: the simulator accepted the kick-off (%u trial(s) ahead of it)", r->queued_ahead);
      break;
    case R::STARTED:
      ROS_INFO("kickoff_controller: trial %u started", r->trial);
      break;
    case R::FINISHED:
      ROS_INFO("kickoff_controller: trial %u finished: %s", r->trial, r->reason.c_str());
      break;
    case R::REFUSED:
      ROS_ERROR("kickoff_controller: the simulator refused the kick-off%s: %s",
                r->field.empty() ? "" : (" (field " + r->field + ")").c_str(), r->reason.c_str());
      refused_ = true;
      exit_code_ = 1;
      break;
    case R::FAILED:
      ROS_ERROR("kickoff_controller: trial %u failed: %s", r->trial, r->reason.c_str());
      exit_code_ = 1;
      break;
    default:
      break;
  }
}

int KickoffController::Run() {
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
  if (!ros::ok()) return 0;
  // The simulator answers on kickoff_result: be connected before it can answer.
  const ros::WallTime connect_deadline = ros::WallTime::now() + ros::WallDuration(2.0);
  while (ros::ok() && result_sub_.getNumPublishers() == 0 && ros::WallTime::now() < connect_deadline) {
    ros::WallDuration(0.01).sleep();
  }
  std_msgs::Header header;
  header.stamp = ros::Time::now();
  granular_hopper::KickoffProfile msg = ToMsg(options_.profile, header);
  msg.drive = options_.drive;
  sent_stamp_ = header.stamp;
  sent_ = true;
  pub_.publish(msg);
  if (options_.drive == granular_hopper::KickoffProfile::DRIVE_SPRING) {
    ROS_INFO("kickoff_controller: published kick-off on %s: spring release at %.1f deg", pub_.getTopic().c_str(),
             core::RadToDeg(options_.profile.angle_rad()));
  } else {
    ROS_INFO("kickoff_controller: published kick-off on %s: Fmax %.1f N, t_end %.3f s, angle %.1f deg%s",
             pub_.getTopic().c_str(), options_.profile.f_max_N(), options_.profile.DriveEnd(),
             core::RadToDeg(options_.profile.angle_rad()), options_.profile.IsSampled() ? " (sampled)" : "");
  }
  // A refused command will never run: say so by exiting non-zero instead of waiting forever.
  while (ros::ok() && !refused_) {
    ros::spinOnce();
    ros::WallDuration(0.01).sleep();
  }
  return exit_code_;
}

}  // namespace granular_hopper_ros
