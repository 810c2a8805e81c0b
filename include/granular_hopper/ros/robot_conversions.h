// Free functions between the robot core's types and ROS messages; pure, each with a test (test_conversions.cpp).
//
// The robot is planar in the x-z plane of the world: a planar angle a (counter-clockwise, x towards z) is a
// rotation of -a about +y in 3D (REP 103), so a nose-up body has a negative pitch in its quaternion.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include <geometry_msgs/Pose.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/WrenchStamped.h>
#include <granular_hopper/HopMetrics.h>
#include <granular_hopper/HopperState.h>
#include <granular_hopper/KickoffProfile.h>
#include <granular_hopper/LegCommand.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <tf2_msgs/TFMessage.h>

#include "granular_hopper/robot/hop.h"
#include "granular_hopper/robot/hopper_frames.h"

namespace granular_hopper_ros {

namespace core = granular_hopper::core;
namespace robot = granular_hopper::robot;

/// A planar pose (x, z, CCW angle) as a 3D pose at y = 0.
geometry_msgs::Pose ToPoseMsg(const robot::LinkPose2& pose);
/// Inverse of ToPoseMsg; throws core::InvalidArgument if the pose leaves the x-z plane (y, or a rotation about
/// another axis than y, above 1e-6).
robot::LinkPose2 FromPoseMsg(const geometry_msgs::Pose& pose);

/// The drive a kick-off command asks for: DRIVE_DEFAULT is `configured`. Throws core::InvalidArgument naming an
/// unknown value.
robot::LegDrive RobotDriveOf(const granular_hopper::KickoffProfile& msg, robot::LegDrive configured);

/// A robot's kick-off command, validated as the simulator runs it: the drive, and for the leg actuator its profile
/// (a spring release reads only the angle; the profile's fields are the actuator's).
struct RobotKickoff {
  robot::LegDrive drive = robot::LegDrive::kSpring;
  double angle_rad = 0.0;
  std::optional<core::KickoffProfile> profile;  // set for kForceProfile
};
/// Throws core::InvalidArgument naming the field, its value and the allowed range.
RobotKickoff RobotKickoffFromMsg(const granular_hopper::KickoffProfile& msg, robot::LegDrive configured);

/// Validates a LegCommand: finite and |leg_force| <= max_force_N; throws core::InvalidArgument naming the value.
double FromMsg(const granular_hopper::LegCommand& msg, double max_force_N);

/// Frame ids of the robot's tf tree: the world and each URDF link, with an optional prefix (several robots).
struct RobotFrameIds {
  std::string world = "world";
  std::string base;
  std::array<std::string, robot::kNumLegLinks> links;
  std::string sole;  // the sole centre, fixed in the foot link (not a URDF link): where the foot wrench acts
};
RobotFrameIds MakeRobotFrameIds(const robot::HopperModel& model, const std::string& world_frame,
                                const std::string& tf_prefix);

/// world -> base_link, then each link in its URDF parent (as robot_state_publisher would give from joint_states),
/// and foot -> sole (the sole centre, axes of the foot link).
tf2_msgs::TFMessage ToTfMsg(const robot::HopSample& s, const RobotFrameIds& frames, const ros::Time& stamp);
/// The URDF joints of the leg's tree (positions only: the loop closures are not joints a tree can hold).
sensor_msgs::JointState ToJointStateMsg(const robot::HopSample& s, const robot::HopperModel& model,
                                        const ros::Time& stamp);
/// An IMU reading in the body's axes (header.frame_id: base_link): specific force in linear_acceleration (x, z), the
/// pitch rate in angular_velocity (about y: a nose-up rate is negative), no orientation (covariance[0] = -1, REP 145).
sensor_msgs::Imu ToImuMsg(const robot::ImuReading& r, const std_msgs::Header& header);
/// The planar part of an IMU message (y of the force and x, z of the rate are out of the plane and not used). Throws
/// core::InvalidArgument if it is not finite.
robot::ImuReading FromImuMsg(const sensor_msgs::Imu& msg);
/// Force the bed exerts on the foot, world axes, and its moment about the sole centre (header.frame_id: world).
geometry_msgs::WrenchStamped ToFootWrenchMsg(const robot::HopSample& s, const std_msgs::Header& header);
/// The same wrench in the sole frame (header.frame_id should be RobotFrameIds::sole): force in the foot's axes, so
/// that rviz draws it at the foot; the moment about the sole centre as in ToFootWrenchMsg.
geometry_msgs::WrenchStamped ToSoleWrenchMsg(const robot::HopSample& s, const std_msgs::Header& header);
/// Force the leg pushes the foot with (drive plus command, along the leg axis), world axes.
geometry_msgs::WrenchStamped ToLegWrenchMsg(const robot::HopSample& s, const std_msgs::Header& header);
geometry_msgs::PoseStamped ToBodyPoseMsg(const robot::HopSample& s, const std_msgs::Header& header);
/// The sole centre, oriented as the foot.
geometry_msgs::PoseStamped ToFootPoseMsg(const robot::HopSample& s, const std_msgs::Header& header);
granular_hopper::HopperState ToHopperStateMsg(const robot::HopSample& s, std::uint32_t trial,
                                              const std_msgs::Header& header);
/// HopMetrics phase value of a robot phase (PHASE_STANCE ... PHASE_STUCK).
std::uint8_t ToPhaseMsg(robot::RobotPhase phase);
/// Running figures of a hop (take-off and flight fields NaN until they are known); plate-only fields NaN.
granular_hopper::HopMetrics ToMsg(const robot::HopResult& r, const robot::HopSample& s, double release_sole_x_m,
                                  std::uint32_t trial, bool final, const std_msgs::Header& header);

}  // namespace granular_hopper_ros
