// Everything the simulator publishes about a plate, each message also written to the bag (if any) with the
// same stamp, so the bag holds exactly what subscribers saw and nothing is dropped.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include <ros/ros.h>

#include "granular_hopper/core/hop_metrics.h"
#include "granular_hopper/core/plate_backend.h"
#include "granular_hopper/core/plate_state.h"
#include "granular_hopper/ros/bag_writer.h"

namespace granular_hopper_ros {

namespace core = granular_hopper::core;

struct FrameIds {
  std::string world = "world";
  std::string plate = "plate";
};

class PlateTopics {
 public:
  /// bag may be null (no recording).
  PlateTopics(ros::NodeHandle& nh, FrameIds frames, BagWriter* bag);

  /// Only the plate's tf: while idle rviz still shows the plate; metrics belong to trials.
  void PublishTransform(const ros::Time& stamp, const core::PlateState& state);
  /// tf, contact, wrenches, pose, twist and metrics of one instant.
  void PublishState(const ros::Time& stamp, const core::PlateState& state, const Eigen::Vector3d& axis_W,
                    const core::HopMetrics& metrics, std::uint32_t trial, bool final);
  /// The grain field (PointCloud2) and the added-mass region (MarkerArray), for backends with grains.
  void PublishParticles(const ros::Time& stamp, const core::ParticleView& grains, const core::PlateState& state);

 private:
  template <typename M>
  void Send(ros::Publisher& pub, const M& msg, const ros::Time& stamp);

  FrameIds frames_;
  BagWriter* bag_;
  ros::Publisher tf_pub_, contact_pub_, terrain_wrench_pub_, command_pub_, pose_pub_, twist_pub_, metrics_pub_,
      particles_pub_, markers_pub_;
};

}  // namespace granular_hopper_ros
