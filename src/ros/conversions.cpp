#include "granular_hopper/ros/conversions.h"

#include <cmath>
#include <limits>

#include "granular_hopper/core/errors.h"

namespace granular_hopper_ros {

using core::Interval;
using core::RequireIn;

geometry_msgs::Vector3 ToVector3Msg(const Eigen::Vector3d& v) {
  geometry_msgs::Vector3 m;
  m.x = v.x();
  m.y = v.y();
  m.z = v.z();
  return m;
}

Eigen::Vector3d FromVector3Msg(const geometry_msgs::Vector3& v) { return {v.x, v.y, v.z}; }

ros::Time ToRosTime(std::int64_t ns) {
  ros::Time t;
  t.fromNSec(static_cast<std::uint64_t>(ns));
  return t;
}

std::int64_t ToNanoseconds(const ros::Time& t) { return static_cast<std::int64_t>(t.toNSec()); }

std::int64_t SecondsToNanoseconds(double seconds) {
  RequireIn("time", seconds, Interval::Closed(0.0, 4.0e9), "s");
  return static_cast<std::int64_t>(std::llround(seconds * 1e9));
}

core::KickoffProfile FromMsg(const granular_hopper::KickoffProfile& msg) {
  if (msg.times.empty() && msg.forces.empty()) {
    return core::KickoffProfile::HalfSine(msg.f_max, msg.t_end, msg.angle);
  }
  // The sampled shape replaces the half sine, but its scalar fields must still be sane numbers.
  RequireIn("kick-off f_max", msg.f_max, Interval::NonNegative(), "N");
  RequireIn("kick-off t_end", msg.t_end, Interval::NonNegative(), "s");
  return core::KickoffProfile::Sampled(msg.times, msg.forces, msg.angle);
}

granular_hopper::KickoffProfile ToMsg(const core::KickoffProfile& p, const std_msgs::Header& header) {
  granular_hopper::KickoffProfile m;
  m.header = header;
  m.f_max = p.f_max_N();
  m.t_end = p.t_end_s();
  m.angle = p.angle_rad();
  m.times = p.times_s();
  m.forces = p.forces_N();
  return m;
}

granular_hopper::PlateContact ToPlateContactMsg(const core::PlateState& s, const std_msgs::Header& header) {
  granular_hopper::PlateContact m;
  m.header = header;
  granular_hopper::FaceForce* faces[core::kNumPlateFaces] = {&m.bottom, &m.top, &m.front, &m.back, &m.left, &m.right};
  for (int i = 0; i < core::kNumPlateFaces; ++i) {
    faces[i]->normal = ToVector3Msg(s.faces[i].normal_W);
    faces[i]->tangential = ToVector3Msg(s.faces[i].tangential_W);
  }
  m.n_bottom = s.n_bottom_N;
  m.f_friction = s.f_friction_N;
  m.mu_eff = core::EffectiveFriction(s.f_friction_N, s.n_bottom_N);
  return m;
}

geometry_msgs::PoseStamped ToPoseMsg(const core::PlateState& s, const std_msgs::Header& header) {
  geometry_msgs::PoseStamped m;
  m.header = header;
  m.pose.position.x = s.p_WPo_m.x();
  m.pose.position.y = s.p_WPo_m.y();
  m.pose.position.z = s.p_WPo_m.z();
  m.pose.orientation.w = 1.0;
  return m;
}

geometry_msgs::TwistStamped ToTwistMsg(const core::PlateState& s, const std_msgs::Header& header) {
  geometry_msgs::TwistStamped m;
  m.header = header;
  m.twist.linear = ToVector3Msg(s.v_WPo_mps);
  return m;
}

geometry_msgs::WrenchStamped ToTerrainWrenchMsg(const core::PlateState& s, const std_msgs::Header& header) {
  geometry_msgs::WrenchStamped m;
  m.header = header;
  m.wrench.force = ToVector3Msg(s.F_Po_W_N);
  return m;
}

geometry_msgs::WrenchStamped ToCommandWrenchMsg(const core::PlateState& s, const Eigen::Vector3d& axis_W,
                                                const std_msgs::Header& header) {
  geometry_msgs::WrenchStamped m;
  m.header = header;
  m.wrench.force = ToVector3Msg(s.drive_force_N * axis_W);
  return m;
}

geometry_msgs::TransformStamped ToTransformMsg(const core::PlateState& s, const std_msgs::Header& header,
                                               const std::string& child_frame_id) {
  geometry_msgs::TransformStamped m;
  m.header = header;
  m.child_frame_id = child_frame_id;
  m.transform.translation = ToVector3Msg(s.p_WPo_m);
  m.transform.rotation.w = 1.0;
  return m;
}

granular_hopper::HopMetrics ToMsg(const core::HopMetrics& h, std::uint32_t trial, bool final,
                                  const std_msgs::Header& header) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  granular_hopper::HopMetrics m;
  m.header = header;
  m.phase = static_cast<std::uint8_t>(h.phase);
  m.phase_name = core::PhaseName(h.phase);
  m.trial = trial;
  m.final = final;
  m.time = h.time_s;
  m.depth = h.depth_m;
  m.axis_travel = h.axis_travel_m;
  m.slip = h.slip_m;
  m.intrusion_speed = h.intrusion_speed_mps;
  m.peak_intrusion_speed = h.peak_intrusion_speed_mps;
  m.mu_eff = h.mu_eff;
  m.mean_mu_eff = h.mean_mu_eff;
  m.added_mass = h.added_mass_kg;
  m.efficiency = kNaN;
  m.takeoff_velocity.x = m.takeoff_velocity.y = m.takeoff_velocity.z = kNaN;
  return m;
}

core::HopMetrics FromMsg(const granular_hopper::HopMetrics& m) {
  if (m.phase > static_cast<std::uint8_t>(core::HopPhase::kRest)) {
    throw core::InvalidArgument("HopMetrics phase = " + std::to_string(m.phase) + " is out of range: expected [0, 4]");
  }
  core::HopMetrics h;
  h.phase = static_cast<core::HopPhase>(m.phase);
  h.time_s = m.time;
  h.depth_m = m.depth;
  h.axis_travel_m = m.axis_travel;
  h.slip_m = m.slip;
  h.intrusion_speed_mps = m.intrusion_speed;
  h.peak_intrusion_speed_mps = m.peak_intrusion_speed;
  h.mu_eff = m.mu_eff;
  h.mean_mu_eff = m.mean_mu_eff;
  h.added_mass_kg = m.added_mass;
  return h;
}

}  // namespace granular_hopper_ros
