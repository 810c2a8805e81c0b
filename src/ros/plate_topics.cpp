#include "granular_hopper/ros/plate_topics.h"

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <geometry_msgs/WrenchStamped.h>
#include <granular_hopper/HopMetrics.h>
#include <granular_hopper/PlateContact.h>
#include <tf2_msgs/TFMessage.h>

#include "granular_hopper/ros/conversions.h"

namespace granular_hopper_ros {

PlateTopics::PlateTopics(ros::NodeHandle& nh, FrameIds frames, BagWriter* bag) : frames_(std::move(frames)), bag_(bag) {
  tf_pub_ = nh.advertise<tf2_msgs::TFMessage>("/tf", 1000);
  contact_pub_ = nh.advertise<granular_hopper::PlateContact>("plate/contact", 1000);
  terrain_wrench_pub_ = nh.advertise<geometry_msgs::WrenchStamped>("plate/terrain_wrench", 1000);
  command_pub_ = nh.advertise<geometry_msgs::WrenchStamped>("plate/command", 1000);
  pose_pub_ = nh.advertise<geometry_msgs::PoseStamped>("plate/pose", 1000);
  twist_pub_ = nh.advertise<geometry_msgs::TwistStamped>("plate/twist", 1000);
  metrics_pub_ = nh.advertise<granular_hopper::HopMetrics>("hop/metrics", 1000);
  particles_pub_ = nh.advertise<sensor_msgs::PointCloud2>("terrain/particles", 10);
  markers_pub_ = nh.advertise<visualization_msgs::MarkerArray>("terrain/added_mass", 10);
}

template <typename M>
void PlateTopics::Send(ros::Publisher& pub, const M& msg, const ros::Time& stamp) {
  pub.publish(msg);
  if (bag_) bag_->Write(pub.getTopic(), stamp, msg);
}

void PlateTopics::PublishParticles(const ros::Time& stamp, const core::ParticleView& grains,
                                   const core::PlateState& state) {
  std_msgs::Header h;
  h.stamp = stamp;
  h.frame_id = frames_.world;
  Send(particles_pub_, ToPointCloud2(grains, state.v_WPo_mps, h), stamp);
  Send(markers_pub_, ToAddedMassMarkers(grains, state.v_WPo_mps, state.p_WPo_m, state.added_mass_kg, h), stamp);
}

void PlateTopics::PublishTransform(const ros::Time& stamp, const core::PlateState& state) {
  std_msgs::Header h;
  h.stamp = stamp;
  h.frame_id = frames_.world;
  tf2_msgs::TFMessage tf;
  tf.transforms.push_back(ToTransformMsg(state, h, frames_.plate));
  Send(tf_pub_, tf, stamp);
}

void PlateTopics::PublishState(const ros::Time& stamp, const core::PlateState& state, const Eigen::Vector3d& axis_W,
                               const core::HopMetrics& metrics, std::uint32_t trial, bool final) {
  PublishTransform(stamp, state);
  std_msgs::Header h;
  h.stamp = stamp;
  h.frame_id = frames_.world;
  Send(contact_pub_, ToPlateContactMsg(state, h), stamp);
  Send(terrain_wrench_pub_, ToTerrainWrenchMsg(state, h), stamp);
  Send(command_pub_, ToCommandWrenchMsg(state, axis_W, h), stamp);
  Send(pose_pub_, ToPoseMsg(state, h), stamp);
  Send(twist_pub_, ToTwistMsg(state, h), stamp);
  Send(metrics_pub_, ToMsg(metrics, trial, final, h), stamp);
}

}  // namespace granular_hopper_ros
