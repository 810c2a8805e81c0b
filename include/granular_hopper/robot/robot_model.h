// The hopper's mass properties and geometry, read from its URDF with urdfdom, plus the leg's loop closures.
//
// URDF is a tree, so it carries the links, their inertias, the joints of the tree and the foot's collision box;
// the two joints that close the leg's loops (upper rocker to knee, lower rocker to foot) and the knee gear are
// not expressible there and come from the robot config (LoopClosures). Only the sagittal plane is used: x and z
// of every position, the y-y moment of inertia, joints turning about +-y.
#pragma once

#include <array>
#include <optional>
#include <string>

#include "granular_hopper/robot/leg_linkage.h"

namespace granular_hopper::robot {

/// Planar mass properties of one link, in its URDF link frame.
struct LinkInertia2 {
  std::string name;
  double mass_kg = 0.0;
  Vec2 p_com_m = Vec2::Zero();  // centre of mass in the link frame
  double inertia_kgm2 = 0.0;    // about the y axis through the centre of mass
  /// Angle of the URDF link frame relative to the bar direction the linkage solver uses (0 for bracket and foot).
  double frame_from_bar_rad = 0.0;
};

/// The joints that close the loops, and the knee gear (config: robot.leg).
struct LoopClosures {
  Vec2 p_upper_rocker_tip{0.0, -0.06};    // in the upper rocker's link frame
  Vec2 p_knee_upper_attach{-0.025, 0.0};  // on the knee bracket
  Vec2 p_lower_rocker_tip{0.0, -0.06};    // in the lower rocker's link frame
  Vec2 p_foot_lower_attach{0.0, 0.025};   // on the foot
  double knee_ratio = -1.0;
};

/// Names of the URDF elements the hopper needs (the defaults are urdf/hopper.urdf's).
struct HopperUrdfNames {
  std::string base = "base_link";
  std::array<std::string, kNumLegLinks> links{"thigh", "upper_rocker", "knee", "shin", "lower_rocker", "foot"};
  // Joint whose child is each leg link, in LegLink order: hip, upper rocker pivot, knee, shin pivot, lower rocker
  // pivot, ankle.
  std::array<std::string, kNumLegLinks> joints{"hip",        "upper_rocker_joint", "knee_joint",
                                               "shin_joint", "lower_rocker_joint", "ankle"};
};

struct HopperModel {
  LinkInertia2 body;
  std::array<LinkInertia2, kNumLegLinks> leg;
  LegGeometry geometry;
  HopperUrdfNames names;
  // The foot's sole: the bottom face of its collision box.
  Vec2 p_F_sole_centre_m = Vec2::Zero();  // in the foot frame
  double sole_length_m = 0.0;             // along the foot's x
  double sole_width_m = 0.0;
  double foot_thickness_m = 0.0;  // of the collision box, along the foot's z
  // +1 for a joint turning about +y, -1 about -y, in LegLink order (the joint whose child is that link).
  std::array<double, kNumLegLinks> joint_axis_sign{1.0, 1.0, 1.0, 1.0, 1.0, 1.0};
  // The body's collision box in the body frame (its underside must stay above the sole when standing).
  Vec2 body_box_centre_m = Vec2::Zero();
  Vec2 body_box_half_m = Vec2::Zero();
  double TotalMass() const;
};

/// The URDF tree's parent of each leg link; nullopt for the body (thigh and upper rocker hang from it).
std::optional<LegLink> LegLinkParent(LegLink link);

/// Parses URDF text. Throws InvalidArgument naming the element for a missing link, joint, inertial block, foot
/// collision box, a joint that is not revolute about +-y or hangs under the wrong parent, or a non-positive mass.
HopperModel LoadHopperModel(const std::string& urdf_xml, const LoopClosures& closures,
                            const HopperUrdfNames& names = {}, const std::string& source = "URDF");
HopperModel LoadHopperModelFile(const std::string& path, const LoopClosures& closures,
                                const HopperUrdfNames& names = {});

}  // namespace granular_hopper::robot
