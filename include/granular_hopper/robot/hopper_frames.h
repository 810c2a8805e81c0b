// The hopper's links as the URDF tree sees them, for tf and joint_states: each link's pose in its tree parent,
// and the joint positions with which a forward-kinematics tree (robot_state_publisher) reproduces the poses the
// closed-loop linkage solved.
#pragma once

#include <array>

#include "granular_hopper/robot/hopper_dynamics.h"

namespace granular_hopper::robot {

/// Pose of C in P's frame, from both in the world (planar: origin and CCW angle in x-z).
LinkPose2 PoseInParent(const LinkPose2& X_WP, const LinkPose2& X_WC);

/// Each leg link's pose in its URDF parent (LegLinkParent; the body for thigh and upper rocker), in LegLink order.
std::array<LinkPose2, kNumLegLinks> LegPosesInParents(const HopperKinematics& k);

/// URDF joint positions [rad] of the joints whose children are the leg links, in LegLink order, wrapped to
/// (-pi, pi]. A joint turning about +y by q pitches its child by q, which is a CCW planar angle of -q.
std::array<double, kNumLegLinks> JointPositions(const HopperModel& model, const HopperKinematics& k);

}  // namespace granular_hopper::robot
