#include "granular_hopper/ros/robot_topics.h"

#include <granular_hopper/HopMetrics.h>
#include <granular_hopper/HopperState.h>

#include "granular_hopper/ros/conversions.h"

namespace granular_hopper_ros {

RobotTopics::RobotTopics(ros::NodeHandle& nh, RobotFrameIds frames, const robot::HopperModel& model, BagWriter* bag,
                         bool with_grains, double gravity_mps2)
    : frames_(std::move(frames)), model_(model), bag_(bag), gravity_mps2_(gravity_mps2) {
  imu_pub_ = nh.advertise<sensor_msgs::Imu>("hopper/imu", 1000);
  tf_pub_ = nh.advertise<tf2_msgs::TFMessage>("/tf", 1000);
  joints_pub_ = nh.advertise<sensor_msgs::JointState>("joint_states", 1000);
  foot_wrench_pub_ = nh.advertise<geometry_msgs::WrenchStamped>("hopper/foot_wrench", 1000);
  sole_wrench_pub_ = nh.advertise<geometry_msgs::WrenchStamped>("hopper/foot_wrench_sole", 1000);
  leg_wrench_pub_ = nh.advertise<geometry_msgs::WrenchStamped>("hopper/leg_wrench", 1000);
  body_pose_pub_ = nh.advertise<geometry_msgs::PoseStamped>("hopper/body_pose", 1000);
  foot_pose_pub_ = nh.advertise<geometry_msgs::PoseStamped>("hopper/foot_pose", 1000);
  state_pub_ = nh.advertise<granular_hopper::HopperState>("hopper/state", 1000);
  metrics_pub_ = nh.advertise<granular_hopper::HopMetrics>("hop/metrics", 1000);
  leg_command_topic_ = nh.resolveName("hopper/leg_command");
  if (with_grains) {
    particles_pub_ = nh.advertise<sensor_msgs::PointCloud2>("terrain/particles", 10);
    markers_pub_ = nh.advertise<visualization_msgs::MarkerArray>("terrain/added_mass", 10);
  }
}

void RobotTopics::PublishGrains(const ros::Time& stamp, const core::ParticleView& grains, const robot::FootMotion& foot,
                                double added_mass_kg) {
  std_msgs::Header h;
  h.stamp = stamp;
  h.frame_id = frames_.world;
  const Eigen::Vector3d v(foot.v_WSo.x(), 0.0, foot.v_WSo.y()), p(foot.p_WSo.x(), 0.0, foot.p_WSo.y());
  Send(particles_pub_, ToPointCloud2(grains, v, h), stamp);
  Send(markers_pub_, ToAddedMassMarkers(grains, v, p, added_mass_kg, h), stamp);
}

template <typename M>
void RobotTopics::Send(ros::Publisher& pub, const M& msg, const ros::Time& stamp) {
  pub.publish(msg);
  if (bag_) bag_->Write(pub.getTopic(), stamp, msg);
}

void RobotTopics::RecordLegCommand(const granular_hopper::LegCommand& msg, const ros::Time& stamp) {
  if (bag_) bag_->Write(leg_command_topic_, stamp, msg);
}

void RobotTopics::PublishPose(const ros::Time& stamp, const robot::HopSample& s) {
  Send(tf_pub_, ToTfMsg(s, frames_, stamp), stamp);
  Send(joints_pub_, ToJointStateMsg(s, model_, stamp), stamp);
  if (s.phase == robot::RobotPhase::kStanding || !imu_before_) imu_before_ = s;
  std_msgs::Header h;
  h.stamp = stamp;
  h.frame_id = frames_.base;
  Send(imu_pub_, ToImuMsg(robot::ImuBetween(*imu_before_, s, gravity_mps2_), h), stamp);
  imu_before_ = s;
}

void RobotTopics::PublishSample(const ros::Time& stamp, const robot::HopSample& s, const robot::HopResult& result,
                                double release_sole_x_m, std::uint32_t trial, bool final) {
  PublishPose(stamp, s);
  std_msgs::Header h;
  h.stamp = stamp;
  h.frame_id = frames_.world;
  Send(foot_wrench_pub_, ToFootWrenchMsg(s, h), stamp);
  std_msgs::Header sole = h;
  sole.frame_id = frames_.sole;
  Send(sole_wrench_pub_, ToSoleWrenchMsg(s, sole), stamp);
  Send(leg_wrench_pub_, ToLegWrenchMsg(s, h), stamp);
  Send(body_pose_pub_, ToBodyPoseMsg(s, h), stamp);
  Send(foot_pose_pub_, ToFootPoseMsg(s, h), stamp);
  Send(metrics_pub_, ToMsg(result, s, release_sole_x_m, trial, final, h), stamp);
}

void RobotTopics::PublishState(const ros::Time& stamp, const robot::HopSample& s, std::uint32_t trial) {
  std_msgs::Header h;
  h.stamp = stamp;
  h.frame_id = frames_.world;
  Send(state_pub_, ToHopperStateMsg(s, trial, h), stamp);
}

}  // namespace granular_hopper_ros
