// Free functions between the core's types and ROS messages (as cartographer_ros's msg_conversion).
// Everything here is pure: no node handles, no master; each has a round-trip test.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <geometry_msgs/Vector3.h>
#include <geometry_msgs/WrenchStamped.h>
#include <granular_hopper/HopMetrics.h>
#include <granular_hopper/KickoffProfile.h>
#include <granular_hopper/PlateContact.h>
#include <ros/time.h>
#include <sensor_msgs/PointCloud2.h>
#include <visualization_msgs/MarkerArray.h>

#include "granular_hopper/core/hop_metrics.h"
#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/core/plate_backend.h"
#include "granular_hopper/core/plate_state.h"

namespace granular_hopper_ros {

namespace core = granular_hopper::core;

geometry_msgs::Vector3 ToVector3Msg(const Eigen::Vector3d& v);
Eigen::Vector3d FromVector3Msg(const geometry_msgs::Vector3& v);

/// Sim time is kept as integer nanoseconds so that stamps are exact and replays bit-identical.
ros::Time ToRosTime(std::int64_t nanoseconds);
std::int64_t ToNanoseconds(const ros::Time& t);
/// Seconds to integer nanoseconds, rounded to the nearest; throws InvalidArgument for negative or non-finite.
std::int64_t SecondsToNanoseconds(double seconds);

/// Validates: throws core::InvalidArgument naming the field, its value and the allowed range.
core::KickoffProfile FromMsg(const granular_hopper::KickoffProfile& msg);
granular_hopper::KickoffProfile ToMsg(const core::KickoffProfile& profile, const std_msgs::Header& header);
/// FromMsg for a plate trial: the drive must be DRIVE_DEFAULT or DRIVE_FORCE_PROFILE (a plate has no spring).
core::KickoffProfile FromPlateMsg(const granular_hopper::KickoffProfile& msg);

/// Per-face forces, N_bottom, F_friction and mu_eff of a plate state (header.frame_id is the world frame).
granular_hopper::PlateContact ToPlateContactMsg(const core::PlateState& state, const std_msgs::Header& header);
/// Pose of the plate's bottom-face centre; the plate does not rotate.
geometry_msgs::PoseStamped ToPoseMsg(const core::PlateState& state, const std_msgs::Header& header);
geometry_msgs::TwistStamped ToTwistMsg(const core::PlateState& state, const std_msgs::Header& header);
/// Total force the bed exerts on the plate, at the bottom-face centre.
geometry_msgs::WrenchStamped ToTerrainWrenchMsg(const core::PlateState& state, const std_msgs::Header& header);
/// The drive force vector applied to the plate (magnitude along the profile's axis).
geometry_msgs::WrenchStamped ToCommandWrenchMsg(const core::PlateState& state, const Eigen::Vector3d& axis_W,
                                                const std_msgs::Header& header);
geometry_msgs::TransformStamped ToTransformMsg(const core::PlateState& state, const std_msgs::Header& header,
                                               const std::string& child_frame_id);
/// The grain field as PointCloud2 (float32 fields x y z vx vy vz v_norm radius; positions in the PlateState
/// frame). v_norm is eq. 2 against the plate velocity, NaN while the plate is still.
sensor_msgs::PointCloud2 ToPointCloud2(const core::ParticleView& grains, const Eigen::Vector3d& v_plate,
                                       const std_msgs::Header& header);
/// The added-mass region (grains with v_norm above the view's threshold) as a red sphere list, plus a text
/// label with its mass; an empty list (action DELETE) while the plate is still.
/// v_body_W: the plate's or foot's velocity (eq. 2's divisor); the label floats above p_body_W.
visualization_msgs::MarkerArray ToAddedMassMarkers(const core::ParticleView& grains, const Eigen::Vector3d& v_body_W,
                                                   const Eigen::Vector3d& p_body_W, double added_mass_kg,
                                                   const std_msgs::Header& header);

/// Plate-trial metrics: efficiency and take-off velocity are NaN (they belong to robot hops).
granular_hopper::HopMetrics ToMsg(const core::HopMetrics& metrics, std::uint32_t trial, bool final,
                                  const std_msgs::Header& header);
core::HopMetrics FromMsg(const granular_hopper::HopMetrics& msg);

}  // namespace granular_hopper_ros
