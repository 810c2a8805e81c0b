#include "granular_hopper/ros/robot_conversions.h"

#include <cmath>
#include <limits>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/ros/conversions.h"

namespace granular_hopper_ros {

using core::FormatNumber;
using robot::LegLink;
using robot::Vec2;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

geometry_msgs::Vector3 XZ(const Vec2& v) {
  geometry_msgs::Vector3 m;
  m.x = v.x();
  m.z = v.y();
  return m;
}

geometry_msgs::Point PointXZ(const Vec2& v) {
  geometry_msgs::Point p;
  p.x = v.x();
  p.z = v.y();
  return p;
}

geometry_msgs::Transform ToTransform(const robot::LinkPose2& pose) {
  const geometry_msgs::Pose p = ToPoseMsg(pose);
  geometry_msgs::Transform t;
  t.translation.x = p.position.x;
  t.translation.z = p.position.z;
  t.rotation = p.orientation;
  return t;
}

}  // namespace

geometry_msgs::Pose ToPoseMsg(const robot::LinkPose2& pose) {
  geometry_msgs::Pose m;
  m.position = PointXZ(pose.p_m);
  // A CCW planar angle a is a rotation of -a about +y.
  m.orientation.w = std::cos(-0.5 * pose.angle_rad);
  m.orientation.y = std::sin(-0.5 * pose.angle_rad);
  return m;
}

robot::LinkPose2 FromPoseMsg(const geometry_msgs::Pose& m) {
  const auto& q = m.orientation;
  const double norm = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  if (!(std::abs(m.position.y) <= 1e-6) || !(std::abs(q.x) <= 1e-6 * norm) || !(std::abs(q.z) <= 1e-6 * norm) ||
      !(norm > 0.0)) {
    throw core::InvalidArgument("pose (y = " + FormatNumber(m.position.y) + " m, quaternion x = " + FormatNumber(q.x) +
                                ", z = " + FormatNumber(q.z) +
                                ") leaves the robot's x-z plane: expected y = 0 and a rotation about y only");
  }
  return {Vec2(m.position.x, m.position.z), -2.0 * std::atan2(q.y, q.w)};
}

robot::LegDrive RobotDriveOf(const granular_hopper::KickoffProfile& msg, robot::LegDrive configured) {
  switch (msg.drive) {
    case granular_hopper::KickoffProfile::DRIVE_DEFAULT:
      return configured;
    case granular_hopper::KickoffProfile::DRIVE_FORCE_PROFILE:
      return robot::LegDrive::kForceProfile;
    case granular_hopper::KickoffProfile::DRIVE_SPRING:
      return robot::LegDrive::kSpring;
    default:
      throw core::InvalidArgument("kick-off drive = " + std::to_string(msg.drive) +
                                  " is out of range: expected 0 (default), 1 (force profile) or 2 (spring)");
  }
}

RobotKickoff RobotKickoffFromMsg(const granular_hopper::KickoffProfile& msg, robot::LegDrive configured) {
  RobotKickoff k;
  k.drive = RobotDriveOf(msg, configured);
  core::RequireKickoffAngle(msg.angle);
  k.angle_rad = msg.angle;
  if (k.drive == robot::LegDrive::kForceProfile) k.profile = FromMsg(msg);
  return k;
}

double FromMsg(const granular_hopper::LegCommand& msg, double max_force_N) {
  core::RequireIn("leg command leg_force", msg.leg_force, core::Interval::Closed(-max_force_N, max_force_N), "N");
  return msg.leg_force;
}

RobotFrameIds MakeRobotFrameIds(const robot::HopperModel& model, const std::string& world_frame,
                                const std::string& tf_prefix) {
  const std::string prefix = tf_prefix.empty() || tf_prefix.back() == '/' ? tf_prefix : tf_prefix + "/";
  RobotFrameIds f;
  f.world = world_frame;
  f.base = prefix + model.names.base;
  for (int i = 0; i < robot::kNumLegLinks; ++i) f.links[i] = prefix + model.names.links[i];
  f.sole = prefix + "sole";
  return f;
}

tf2_msgs::TFMessage ToTfMsg(const robot::HopSample& s, const RobotFrameIds& frames, const ros::Time& stamp) {
  tf2_msgs::TFMessage tf;
  geometry_msgs::TransformStamped t;
  t.header.stamp = stamp;
  t.header.frame_id = frames.world;
  t.child_frame_id = frames.base;
  t.transform = ToTransform(s.k.body);
  tf.transforms.push_back(t);
  const auto in_parent = robot::LegPosesInParents(s.k);
  for (int i = 0; i < robot::kNumLegLinks; ++i) {
    const std::optional<LegLink> parent = robot::LegLinkParent(static_cast<LegLink>(i));
    t.header.frame_id = parent ? frames.links[static_cast<int>(*parent)] : frames.base;
    t.child_frame_id = frames.links[i];
    t.transform = ToTransform(in_parent[i]);
    tf.transforms.push_back(t);
  }
  // The sole centre in the foot frame, from where the foot sits in the world.
  const robot::LinkPose2& foot = s.k.leg[static_cast<int>(LegLink::kFoot)];
  t.header.frame_id = frames.links[static_cast<int>(LegLink::kFoot)];
  t.child_frame_id = frames.sole;
  t.transform = ToTransform(robot::LinkPose2{robot::Rotate(-foot.angle_rad, s.k.p_W_sole_centre - foot.p_m), 0.0});
  tf.transforms.push_back(t);
  return tf;
}

sensor_msgs::JointState ToJointStateMsg(const robot::HopSample& s, const robot::HopperModel& model,
                                        const ros::Time& stamp) {
  sensor_msgs::JointState m;
  m.header.stamp = stamp;
  const auto q = robot::JointPositions(model, s.k);
  for (int i = 0; i < robot::kNumLegLinks; ++i) {
    m.name.push_back(model.names.joints[i]);
    m.position.push_back(q[i]);
  }
  return m;
}

sensor_msgs::Imu ToImuMsg(const robot::ImuReading& r, const std_msgs::Header& header) {
  sensor_msgs::Imu m;
  m.header = header;
  m.orientation.w = 1.0;
  m.orientation_covariance[0] = -1.0;
  m.linear_acceleration = XZ(r.f_B_mps2);
  m.angular_velocity.y = -r.w_B_radps;  // counter-clockwise in x-z is a rotation about -y
  return m;
}

robot::ImuReading FromImuMsg(const sensor_msgs::Imu& msg) {
  robot::ImuReading r;
  r.f_B_mps2 = Vec2(msg.linear_acceleration.x, msg.linear_acceleration.z);
  r.w_B_radps = -msg.angular_velocity.y;
  if (!(r.f_B_mps2.allFinite() && std::isfinite(r.w_B_radps)))
    throw core::InvalidArgument("IMU reading (linear_acceleration x " + core::FormatNumber(r.f_B_mps2.x()) + ", z " +
                                core::FormatNumber(r.f_B_mps2.y()) + " m/s^2, angular_velocity y " +
                                core::FormatNumber(msg.angular_velocity.y) + " rad/s) is not finite");
  return r;
}

geometry_msgs::WrenchStamped ToFootWrenchMsg(const robot::HopSample& s, const std_msgs::Header& header) {
  geometry_msgs::WrenchStamped m;
  m.header = header;
  const Eigen::Vector3d w = robot::FootWrenchOf(s);
  m.wrench.force = XZ(Vec2(w.x(), w.y()));
  m.wrench.torque.y = -w.z();  // about the sole centre; counter-clockwise in x-z is a moment about -y
  return m;
}

geometry_msgs::WrenchStamped ToSoleWrenchMsg(const robot::HopSample& s, const std_msgs::Header& header) {
  geometry_msgs::WrenchStamped m = ToFootWrenchMsg(s, header);
  const double a = s.k.leg[static_cast<int>(LegLink::kFoot)].angle_rad;
  m.wrench.force = XZ(robot::Rotate(-a, Vec2(m.wrench.force.x, m.wrench.force.z)));
  return m;  // a rotation about y leaves the moment about y as it is
}

geometry_msgs::WrenchStamped ToLegWrenchMsg(const robot::HopSample& s, const std_msgs::Header& header) {
  geometry_msgs::WrenchStamped m;
  m.header = header;
  m.wrench.force = XZ((s.leg_force_N + s.leg_command_N) * s.leg_axis_W);
  return m;
}

geometry_msgs::PoseStamped ToBodyPoseMsg(const robot::HopSample& s, const std_msgs::Header& header) {
  geometry_msgs::PoseStamped m;
  m.header = header;
  m.pose = ToPoseMsg(s.k.body);
  return m;
}

geometry_msgs::PoseStamped ToFootPoseMsg(const robot::HopSample& s, const std_msgs::Header& header) {
  geometry_msgs::PoseStamped m;
  m.header = header;
  m.pose = ToPoseMsg({s.k.p_W_sole_centre, s.k.sole_angle_rad});
  return m;
}

std::uint8_t ToPhaseMsg(robot::RobotPhase phase) {
  using M = granular_hopper::HopMetrics;
  switch (phase) {
    case robot::RobotPhase::kStanding:
    case robot::RobotPhase::kStance:
      return M::PHASE_STANCE;
    case robot::RobotPhase::kFlight:
      return M::PHASE_FLIGHT;
    case robot::RobotPhase::kLanded:
      return M::PHASE_LANDED;
    case robot::RobotPhase::kStuck:
      return M::PHASE_STUCK;
  }
  return M::PHASE_IDLE;
}

granular_hopper::HopperState ToHopperStateMsg(const robot::HopSample& s, std::uint32_t trial,
                                              const std_msgs::Header& header) {
  granular_hopper::HopperState m;
  m.header = header;
  m.trial = trial;
  m.phase = ToPhaseMsg(s.phase);
  m.time = s.t_s;
  m.body_pose = ToPoseMsg(s.k.body);
  m.body_twist.linear = XZ(s.v_WBo_mps);
  m.body_twist.angular.y = -s.w_B_radps;
  m.com = PointXZ(s.k.p_W_com);
  m.com_velocity = XZ(s.k.v_W_com);
  m.foot_pose = ToPoseMsg({s.k.p_W_sole_centre, s.k.sole_angle_rad});
  m.leg_length = s.leg_length_m;
  m.leg_opening = s.beta_rad;
  m.leg_opening_rate = s.betad_radps;
  m.leg_axis = XZ(s.leg_axis_W);
  m.leg_force = s.leg_force_N;
  m.leg_command = s.leg_command_N;
  m.foot_in_contact = s.contact.in_contact;
  m.foot_normal_force = s.contact.in_contact ? s.contact.n_N : 0.0;
  m.foot_friction_force = s.contact.in_contact ? s.contact.f_friction_N : 0.0;
  m.foot_mu = s.contact.in_contact ? s.contact.mu : kNaN;
  return m;
}

granular_hopper::HopMetrics ToMsg(const robot::HopResult& r, const robot::HopSample& s, double release_sole_x_m,
                                  std::uint32_t trial, bool final, const std_msgs::Header& header) {
  granular_hopper::HopMetrics m;
  m.header = header;
  m.phase = ToPhaseMsg(s.phase);
  m.phase_name = robot::RobotPhaseName(s.phase);
  m.trial = trial;
  m.final = final;
  m.time = s.t_s;
  m.depth = r.sinkage_m;
  m.axis_travel = kNaN;
  m.slip = r.took_off ? r.slip_m : s.k.p_W_sole_centre.x() - release_sole_x_m;
  m.intrusion_speed = -s.k.v_W_sole_centre.y();
  m.peak_intrusion_speed = kNaN;
  m.mu_eff = s.contact.in_contact && s.contact.n_N > 0.0 ? std::abs(s.contact.f_friction_N) / s.contact.n_N : kNaN;
  m.mean_mu_eff = r.took_off ? r.mean_mu_eff : kNaN;
  m.added_mass = kNaN;
  m.energy_used = r.took_off ? r.energy_used_J : s.energy_used_J;
  m.peak_foot_force = r.peak_foot_force_N;
  m.efficiency = m.takeoff_angle = m.takeoff_time = m.jump_height = m.jump_distance = kNaN;
  m.takeoff_velocity.x = m.takeoff_velocity.y = m.takeoff_velocity.z = kNaN;
  if (r.took_off) {
    m.efficiency = r.efficiency;
    m.takeoff_velocity = XZ(r.takeoff_velocity_mps);
    m.takeoff_angle = r.takeoff_angle_rad;
    m.takeoff_time = r.takeoff_time_s;
    m.jump_height = r.jump_height_m;
    m.jump_distance = r.jump_distance_m;
  }
  m.takeoff_pitch_rate = r.takeoff_pitch_rate_radps;
  const bool landed = s.phase == robot::RobotPhase::kLanded;
  m.landing_x = landed ? r.landing_x_m : kNaN;
  m.flight_time = landed ? r.flight_time_s : kNaN;
  m.touchdown_pitch = landed ? r.touchdown_pitch_rad : kNaN;
  using M = granular_hopper::HopMetrics;
  m.landing = !landed ? M::LANDING_UNKNOWN : r.lands_upright ? M::LANDING_ON_FOOT : M::LANDING_NOT_ON_FOOT;
  if (s.phase == robot::RobotPhase::kStuck) m.efficiency = 0.0;
  return m;
}

}  // namespace granular_hopper_ros
