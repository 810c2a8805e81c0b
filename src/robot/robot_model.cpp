#include "granular_hopper/robot/robot_model.h"

#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::robot {

using core::FormatShort;
using core::InvalidArgument;

namespace {

Vec2 XZ(const urdf::Vector3& v) { return Vec2(v.x, v.z); }

// Pitch of a URDF origin, as a counter-clockwise angle in the x-z plane (so a rotation of +a about +y is -a).
double PlanarAngle(const urdf::Rotation& r) {
  double roll, pitch, yaw;
  r.getRPY(roll, pitch, yaw);
  return -pitch;
}

class Reader {
 public:
  Reader(urdf::ModelInterfaceSharedPtr model, std::string source)
      : model_(std::move(model)), source_(std::move(source)) {}

  urdf::LinkConstSharedPtr Link(const std::string& name) const {
    auto link = model_->getLink(name);
    if (!link) Fail("has no link '" + name + "'");
    return link;
  }

  urdf::JointConstSharedPtr Joint(const std::string& name, const std::string& parent, const std::string& child) const {
    auto joint = model_->getJoint(name);
    if (!joint) Fail("has no joint '" + name + "' (" + parent + " -> " + child + ")");
    if (joint->parent_link_name != parent || joint->child_link_name != child) {
      Fail("joint '" + name + "' connects " + joint->parent_link_name + " -> " + joint->child_link_name +
           ", expected " + parent + " -> " + child);
    }
    if (joint->type != urdf::Joint::REVOLUTE && joint->type != urdf::Joint::CONTINUOUS) {
      Fail("joint '" + name + "' must be revolute or continuous (the leg is a planar linkage)");
    }
    const urdf::Vector3& a = joint->axis;
    if (std::abs(std::abs(a.y) - 1.0) > 1e-6 || std::abs(a.x) > 1e-6 || std::abs(a.z) > 1e-6) {
      Fail("joint '" + name + "' turns about (" + FormatShort(a.x) + ", " + FormatShort(a.y) + ", " + FormatShort(a.z) +
           "); the sagittal model needs the y axis, (0 1 0) or (0 -1 0)");
    }
    return joint;
  }

  LinkInertia2 Inertia(const std::string& name) const {
    auto link = Link(name);
    if (!link->inertial) Fail("link '" + name + "' has no <inertial>");
    LinkInertia2 li;
    li.name = name;
    li.mass_kg = link->inertial->mass;
    if (!(li.mass_kg > 0.0) || !std::isfinite(li.mass_kg)) {
      Fail("link '" + name + "' has mass " + FormatShort(li.mass_kg) + " kg; expected (0, inf) kg");
    }
    li.p_com_m = XZ(link->inertial->origin.position);
    // The planar model needs the moment about y through the centre of mass; a rotated inertial frame would mix in
    // ixx and izz, so it must be aligned with the link frame about y (any rotation about y leaves iyy unchanged).
    double roll, pitch, yaw;
    link->inertial->origin.rotation.getRPY(roll, pitch, yaw);
    if (std::abs(roll) > 1e-9 || std::abs(yaw) > 1e-9) {
      Fail("link '" + name + "' has an inertial frame rotated about x or z; the planar model reads iyy as is");
    }
    li.inertia_kgm2 = link->inertial->iyy;
    if (!(li.inertia_kgm2 > 0.0) || !std::isfinite(li.inertia_kgm2)) {
      Fail("link '" + name + "' has iyy " + FormatShort(li.inertia_kgm2) + " kg m^2; expected (0, inf) kg m^2");
    }
    return li;
  }

  [[noreturn]] void Fail(const std::string& what) const { throw InvalidArgument(source_ + " " + what); }

 private:
  urdf::ModelInterfaceSharedPtr model_;
  std::string source_;
};

}  // namespace

double HopperModel::TotalMass() const {
  double m = body.mass_kg;
  for (const auto& l : leg) m += l.mass_kg;
  return m;
}

HopperModel LoadHopperModel(const std::string& urdf_xml, const LoopClosures& closures, const HopperUrdfNames& names,
                            const std::string& source) {
  urdf::ModelInterfaceSharedPtr parsed = urdf::parseURDF(urdf_xml);
  if (!parsed) throw InvalidArgument(source + " is not valid URDF (urdfdom could not parse it)");
  Reader r(parsed, source);
  HopperModel m;
  m.names = names;
  m.body = r.Inertia(names.base);
  for (int i = 0; i < kNumLegLinks; ++i) m.leg[i] = r.Inertia(names.links[i]);
  auto link = [&](LegLink l) -> const std::string& { return names.links[static_cast<int>(l)]; };
  auto joint = [&](LegLink child, const std::string& parent) {
    return r.Joint(names.joints[static_cast<int>(child)], parent, link(child));
  };
  // The tree LegLinkParent describes; the node's tf and joint_states follow the same one.
  std::array<urdf::JointConstSharedPtr, kNumLegLinks> tree_joints;
  for (int i = 0; i < kNumLegLinks; ++i) {
    const std::optional<LegLink> parent = LegLinkParent(static_cast<LegLink>(i));
    tree_joints[i] = joint(static_cast<LegLink>(i), parent ? link(*parent) : names.base);
  }
  const auto& hip = tree_joints[static_cast<int>(LegLink::kThigh)];
  const auto& upper_pivot = tree_joints[static_cast<int>(LegLink::kUpperRocker)];
  const auto& knee = tree_joints[static_cast<int>(LegLink::kKnee)];
  const auto& shin_pivot = tree_joints[static_cast<int>(LegLink::kShin)];
  const auto& lower_pivot = tree_joints[static_cast<int>(LegLink::kLowerRocker)];
  const auto& ankle = tree_joints[static_cast<int>(LegLink::kFoot)];
  auto origin = [](const urdf::JointConstSharedPtr& j) { return XZ(j->parent_to_joint_origin_transform.position); };

  LegGeometry& g = m.geometry;
  g.p_BA = origin(hip);
  g.p_BD = origin(upper_pivot);
  const Vec2 p_thigh_knee = origin(knee);
  g.thigh_m = p_thigh_knee.norm();
  g.p_KC = closures.p_knee_upper_attach;
  g.upper_rocker_m = closures.p_upper_rocker_tip.norm();
  g.p_KE = origin(shin_pivot);
  g.p_KG0 = origin(lower_pivot);
  const Vec2 p_shin_ankle = origin(ankle);
  g.shin_m = p_shin_ankle.norm();
  g.lower_rocker_m = closures.p_lower_rocker_tip.norm();
  g.p_FG = closures.p_foot_lower_attach;
  g.knee_ratio = closures.knee_ratio;
  try {
    g.Validate();
  } catch (const InvalidArgument& e) {
    r.Fail(std::string("gives an unusable leg: ") + e.what());
  }
  // Bars: the solver's bar direction is the line to the distal joint; the URDF frame is offset from it by the
  // direction of that joint in the link frame. Bracket and foot are solved in their own frames (offset 0), as are
  // the joint origins' rotations, which the planar model takes as zero (checked).
  m.leg[static_cast<int>(LegLink::kThigh)].frame_from_bar_rad = Angle(p_thigh_knee);
  m.leg[static_cast<int>(LegLink::kShin)].frame_from_bar_rad = Angle(p_shin_ankle);
  m.leg[static_cast<int>(LegLink::kUpperRocker)].frame_from_bar_rad = Angle(closures.p_upper_rocker_tip);
  m.leg[static_cast<int>(LegLink::kLowerRocker)].frame_from_bar_rad = Angle(closures.p_lower_rocker_tip);
  for (int i = 0; i < kNumLegLinks; ++i) m.joint_axis_sign[i] = tree_joints[i]->axis.y > 0.0 ? 1.0 : -1.0;
  for (const auto& j : tree_joints) {
    if (std::abs(PlanarAngle(j->parent_to_joint_origin_transform.rotation)) > 1e-9) {
      r.Fail("joint '" + j->name + "' has a pitched origin; give the leg's zero pose through the joint positions");
    }
  }

  // Foot sole: the bottom face of the foot's collision box.
  auto foot = r.Link(link(LegLink::kFoot));
  if (!foot->collision || !foot->collision->geometry) r.Fail("link '" + foot->name + "' has no <collision> geometry");
  if (foot->collision->geometry->type != urdf::Geometry::BOX) {
    r.Fail("link '" + foot->name + "' collision geometry must be a <box> (the flat foot plate)");
  }
  const auto* box = static_cast<const urdf::Box*>(foot->collision->geometry.get());
  if (!(box->dim.x > 0.0 && box->dim.y > 0.0 && box->dim.z > 0.0)) {
    r.Fail("link '" + foot->name + "' collision box has a non-positive size");
  }
  m.p_F_sole_centre_m = XZ(foot->collision->origin.position) - Vec2(0.0, 0.5 * box->dim.z);
  m.sole_length_m = box->dim.x;
  m.sole_width_m = box->dim.y;
  m.foot_thickness_m = box->dim.z;
  // Body underside, for the check that the foot, not the body, stands on the ground.
  auto base = r.Link(names.base);
  if (base->collision && base->collision->geometry && base->collision->geometry->type == urdf::Geometry::BOX) {
    const auto* b = static_cast<const urdf::Box*>(base->collision->geometry.get());
    m.body_box_centre_m = XZ(base->collision->origin.position);
    m.body_box_half_m = Vec2(0.5 * b->dim.x, 0.5 * b->dim.z);
  } else {
    r.Fail("link '" + names.base + "' needs a <collision> <box> (its underside must stay clear of the ground)");
  }
  return m;
}

std::optional<LegLink> LegLinkParent(LegLink link) {
  switch (link) {
    case LegLink::kThigh:
    case LegLink::kUpperRocker:
      return std::nullopt;
    case LegLink::kKnee:
      return LegLink::kThigh;
    case LegLink::kShin:
    case LegLink::kLowerRocker:
      return LegLink::kKnee;
    case LegLink::kFoot:
      return LegLink::kShin;
  }
  return std::nullopt;
}

HopperModel LoadHopperModelFile(const std::string& path, const LoopClosures& closures, const HopperUrdfNames& names) {
  std::ifstream in(path);
  if (!in) throw InvalidArgument("cannot read URDF file '" + path + "'");
  std::stringstream text;
  text << in.rdbuf();
  return LoadHopperModel(text.str(), closures, names, "URDF '" + path + "'");
}

}  // namespace granular_hopper::robot
