#include "granular_hopper/ros/conversions.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/dem/probes.h"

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
  RequireIn("kick-off f_max", msg.f_max, Interval::Closed(0.0, core::kMaxKickForceN), "N");
  RequireIn("kick-off t_end", msg.t_end, Interval::Closed(0.0, core::kMaxKickDurationS), "s");
  return core::KickoffProfile::Sampled(msg.times, msg.forces, msg.angle);
}

core::KickoffProfile FromPlateMsg(const granular_hopper::KickoffProfile& msg) {
  using M = granular_hopper::KickoffProfile;
  if (msg.drive != M::DRIVE_DEFAULT && msg.drive != M::DRIVE_FORCE_PROFILE) {
    throw core::InvalidArgument("kick-off drive = " + std::to_string(msg.drive) +
                                (msg.drive == M::DRIVE_SPRING
                                     ? " (spring release) needs the robot; a plate has no spring"
                                     : " is out of range") +
                                ": expected 0 (default) or 1 (force profile) for a plate trial");
  }
  return FromMsg(msg);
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
  m.efficiency = m.takeoff_angle = m.takeoff_time = m.energy_used = m.peak_foot_force = kNaN;
  m.jump_height = m.jump_distance = m.landing_x = m.flight_time = kNaN;
  m.takeoff_pitch_rate = m.touchdown_pitch = kNaN;
  m.landing = granular_hopper::HopMetrics::LANDING_UNKNOWN;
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

namespace granular_hopper_ros {

namespace {
// Eq. 2 with the backend's floor speed (dem::VNormFloor): bounded as the plate stops, never NaN once it has one.
double NormalizedSpeed(const Eigen::Vector3d& v_grain, const Eigen::Vector3d& v_plate, double floor_mps) {
  return granular_hopper::dem::NormalizeVelocity(v_grain, v_plate, floor_mps).v_norm;
}
}  // namespace

sensor_msgs::PointCloud2 ToPointCloud2(const core::ParticleView& g, const Eigen::Vector3d& v_plate,
                                       const std_msgs::Header& header) {
  sensor_msgs::PointCloud2 m;
  m.header = header;
  const char* names[] = {"x", "y", "z", "vx", "vy", "vz", "v_norm", "radius"};
  for (int k = 0; k < 8; ++k) {
    sensor_msgs::PointField f;
    f.name = names[k];
    f.offset = 4 * k;
    f.datatype = sensor_msgs::PointField::FLOAT32;
    f.count = 1;
    m.fields.push_back(f);
  }
  m.height = 1;
  m.width = static_cast<std::uint32_t>(g.size());
  m.point_step = 32;
  m.row_step = m.point_step * m.width;
  m.is_bigendian = false;
  m.is_dense = false;  // v_norm is NaN while the plate is still
  m.data.resize(m.row_step);
  float* out = reinterpret_cast<float*>(m.data.data());
  for (std::size_t i = 0; i < g.size(); ++i, out += 8) {
    const Eigen::Vector3d x = (*g.x)[i] - g.origin;
    const Eigen::Vector3d& v = (*g.v)[i];
    const float rec[8] = {static_cast<float>(x.x()),
                          static_cast<float>(x.y()),
                          static_cast<float>(x.z()),
                          static_cast<float>(v.x()),
                          static_cast<float>(v.y()),
                          static_cast<float>(v.z()),
                          static_cast<float>(NormalizedSpeed(v, v_plate, g.v_norm_floor_mps)),
                          static_cast<float>((*g.radius)[i])};
    std::copy(rec, rec + 8, out);
  }
  return m;
}

visualization_msgs::MarkerArray ToAddedMassMarkers(const core::ParticleView& g, const Eigen::Vector3d& v_body_W,
                                                   const Eigen::Vector3d& p_body_W, double added_mass_kg,
                                                   const std_msgs::Header& header) {
  visualization_msgs::MarkerArray out;
  visualization_msgs::Marker region;
  region.header = header;
  region.ns = "added_mass";
  region.id = 0;
  region.type = visualization_msgs::Marker::SPHERE_LIST;
  region.pose.orientation.w = 1.0;
  region.color.r = 0.9f;
  region.color.g = 0.1f;
  region.color.b = 0.1f;
  region.color.a = 0.8f;
  double r_mean = 0.0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (!(NormalizedSpeed((*g.v)[i], v_body_W, g.v_norm_floor_mps) > g.added_mass_threshold)) continue;
    const Eigen::Vector3d x = (*g.x)[i] - g.origin;
    geometry_msgs::Point p;
    p.x = x.x();
    p.y = x.y();
    p.z = x.z();
    region.points.push_back(p);
    r_mean += (*g.radius)[i];
  }
  if (region.points.empty()) {
    region.action = visualization_msgs::Marker::DELETE;
  } else {
    r_mean /= static_cast<double>(region.points.size());
    region.scale.x = region.scale.y = region.scale.z = 2.0 * r_mean;
  }
  out.markers.push_back(region);
  visualization_msgs::Marker label;
  label.header = header;
  label.ns = "added_mass";
  label.id = 1;
  label.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
  label.pose.position.x = p_body_W.x();
  label.pose.position.y = p_body_W.y();
  label.pose.position.z = p_body_W.z() + 0.05;
  label.pose.orientation.w = 1.0;
  label.scale.z = 0.01;
  label.color.r = label.color.g = label.color.b = label.color.a = 1.0f;
  char text[96];
  std::snprintf(text, sizeof(text), "added mass %.3f kg (%zu grains, v_norm > %.2f)", added_mass_kg,
                region.points.size(), g.added_mass_threshold);
  label.text = text;
  out.markers.push_back(label);
  return out;
}

}  // namespace granular_hopper_ros
