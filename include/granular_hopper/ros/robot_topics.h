// Everything the simulator publishes about the hopping robot, each message also written to the bag (if any)
// with the same stamp, as PlateTopics does for the plate.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <ros/ros.h>

#include <granular_hopper/LegCommand.h>

#include "granular_hopper/robot/hop.h"
#include "granular_hopper/ros/bag_writer.h"
#include "granular_hopper/ros/robot_conversions.h"

namespace granular_hopper_ros {

class RobotTopics {
 public:
  /// bag may be null (no recording). with_grains: the foot stands on a bed of grains (/terrain/particles and
  /// /terrain/added_mass are advertised).
  RobotTopics(ros::NodeHandle& nh, RobotFrameIds frames, const robot::HopperModel& model, BagWriter* bag,
              bool with_grains = false, double gravity_mps2 = 9.81);

  /// Records each leg command when it is applied.
  void RecordLegCommand(const granular_hopper::LegCommand& msg, const ros::Time& stamp);
  /// tf, joint_states and the IMU (/hopper/imu, base_link) only (the robot standing between hops: the IMU reads it
  /// at rest, not the jump from where the last hop landed to where it stands again).
  void PublishPose(const ros::Time& stamp, const robot::HopSample& s);
  /// tf, joint_states, the IMU, foot and leg wrenches, body and foot poses, and the hop's metrics.
  void PublishSample(const ros::Time& stamp, const robot::HopSample& s, const robot::HopResult& result,
                     double release_sole_x_m, std::uint32_t trial, bool final);
  /// The grain field (eq. 2's v_norm against the foot's velocity) and the grains moving with the foot.
  void PublishGrains(const ros::Time& stamp, const core::ParticleView& grains, const robot::FootMotion& foot,
                     double added_mass_kg);
  /// The controller's tick (HopperState).
  void PublishState(const ros::Time& stamp, const robot::HopSample& s, std::uint32_t trial);
  std::string LegCommandTopic() const { return leg_command_topic_; }
  std::uint32_t StateSubscribers() const { return state_pub_.getNumSubscribers(); }

 private:
  template <typename M>
  void Send(ros::Publisher& pub, const M& msg, const ros::Time& stamp);

  RobotFrameIds frames_;
  const robot::HopperModel& model_;
  BagWriter* bag_;
  std::string leg_command_topic_;
  double gravity_mps2_;
  std::optional<robot::HopSample> imu_before_;  // the IMU's previous sample: it reads the mean over the interval
  ros::Publisher imu_pub_, tf_pub_, joints_pub_, foot_wrench_pub_, sole_wrench_pub_, leg_wrench_pub_, body_pose_pub_,
      foot_pose_pub_, state_pub_, metrics_pub_, particles_pub_, markers_pub_;
};

}  // namespace granular_hopper_ros
