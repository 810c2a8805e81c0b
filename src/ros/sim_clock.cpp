#include "granular_hopper/ros/sim_clock.h"

#include <rosgraph_msgs/Clock.h>

#include "granular_hopper/core/stop.h"
#include "granular_hopper/ros/conversions.h"

namespace granular_hopper_ros {

namespace {

constexpr double kIdleTickS = 0.01;          // sim time per idle tick, and its wall duration at rate 1
constexpr double kIdlePublishPeriodS = 0.1;  // between publishes of the resting state while waiting for a command

}  // namespace

SimClock::SimClock(ros::NodeHandle& nh, double rate, double start_time_s)
    : clock_pub_(nh.advertise<rosgraph_msgs::Clock>("/clock", 100)),
      rate_(rate),
      now_ns_(SecondsToNanoseconds(start_time_s)) {}

ros::Time SimClock::Now() const { return ToRosTime(now_ns_); }

void SimClock::Set(std::int64_t ns) {
  now_ns_ = ns;
  // /clock is never written to a bag: `rosbag play --clock` regenerates it from the record times.
  rosgraph_msgs::Clock c;
  c.clock = ToRosTime(now_ns_);
  clock_pub_.publish(c);
}

void SimClock::StartPacing() {
  pace_wall_origin_ = ros::WallTime::now();
  pace_sim_origin_ns_ = now_ns_;
}

void SimClock::PaceTo(std::int64_t ns) const {
  if (rate_ <= 0.0) return;
  const double wall_s = static_cast<double>(ns - pace_sim_origin_ns_) * 1e-9 / rate_;
  const ros::WallTime target = pace_wall_origin_ + ros::WallDuration(wall_s);
  const ros::WallTime now = ros::WallTime::now();
  if (target > now) (target - now).sleep();
}

bool SimClock::IdleTick() {
  ros::WallDuration(kIdleTickS / (rate_ > 0.0 ? rate_ : 1.0)).sleep();
  Set(now_ns_ + SecondsToNanoseconds(kIdleTickS));
  if (last_idle_publish_ns_ >= 0 && now_ns_ - last_idle_publish_ns_ < SecondsToNanoseconds(kIdlePublishPeriodS)) {
    return false;
  }
  last_idle_publish_ns_ = now_ns_;
  return true;
}

void LetPublishersDrain(double wall_s) {
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(wall_s);
  while (ros::ok() && !core::StopRequested() && ros::WallTime::now() < end) {
    ros::spinOnce();
    ros::WallDuration(0.01).sleep();
  }
}

}  // namespace granular_hopper_ros
