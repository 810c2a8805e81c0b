// Sim time of the simulator node: integer nanoseconds published on /clock, paced against the wall clock at a
// real-time factor and idle ticks while no trial runs (a stop request is the core's, core/stop.h).
#pragma once

#include <cstdint>

#include <ros/ros.h>

namespace granular_hopper_ros {

/// Spins for wall_s seconds (or until a stop request) so that messages still queued on outgoing connections reach
/// their subscribers: roscpp drops them if the process exits first, e.g. the final hop metrics after max_trials.
void LetPublishersDrain(double wall_s = 0.5);

class SimClock {
 public:
  /// rate: real-time factor, 0 = as fast as possible. start_time_s: the first /clock (never 0, which ROS reads as
  /// "no time yet").
  SimClock(ros::NodeHandle& nh, double rate, double start_time_s);
  std::int64_t now_ns() const { return now_ns_; }
  ros::Time Now() const;
  /// Moves sim time to ns and publishes /clock.
  void Set(std::int64_t ns);
  /// From here on, PaceTo() keeps sim time at rate x the wall time elapsed since this call.
  void StartPacing();
  /// With rate > 0, sleeps until the wall time at which sim time ns is due.
  void PaceTo(std::int64_t ns) const;
  /// Sleeps one idle tick (10 ms of sim time; its wall time at the rate, or at 1 when unpaced) and advances sim time
  /// by it. Returns true every 0.1 s of sim time: the idle state is due to be published.
  bool IdleTick();

 private:
  ros::Publisher clock_pub_;
  double rate_;
  std::int64_t now_ns_;
  std::int64_t last_idle_publish_ns_ = -1;
  ros::WallTime pace_wall_origin_;
  std::int64_t pace_sim_origin_ns_ = 0;
};

}  // namespace granular_hopper_ros
