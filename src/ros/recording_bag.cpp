#include "granular_hopper/ros/recording_bag.h"

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/WrenchStamped.h>
#include <granular_hopper/KickoffProfile.h>
#include <granular_hopper/LegCommand.h>
#include <ros/exception.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/String.h>

#include <Eigen/Geometry>
#include <cmath>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/ros/bag_writer.h"
#include "granular_hopper/ros/conversions.h"
#include "granular_hopper/ros/robot_conversions.h"

namespace granular_hopper_ros {

namespace diagnosis = granular_hopper::diagnosis;
namespace robot = granular_hopper::robot;

namespace {

const char* const kBodyPose = "/hopper/body_pose";
const char* const kFootPose = "/hopper/foot_pose";
const char* const kFootWrench = "/hopper/foot_wrench";
const char* const kLegCommand = "/hopper/leg_command";
const char* const kImu = "/hopper/imu";
const char* const kJointStates = "/joint_states";
const char* const kKickoff = "/kickoff";
const char* const kConfig = "/granular_hopper/config";

rosbag::Bag OpenForReading(const std::string& path) {
  rosbag::Bag bag;
  try {
    bag.open(path, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    throw std::runtime_error("cannot read recording bag '" + path + "': " + e.what());
  }
  return bag;
}

// A bag with any of these is a robot recording (one without its body pose or IMU is refused for that, not read as a
// plate).
bool HasHopTopics(rosbag::Bag& bag) {
  return rosbag::View(
             bag, rosbag::TopicQuery(std::vector<std::string>{kBodyPose, kFootPose, kFootWrench, kImu, kLegCommand}))
             .size() > 0;
}

core::InvalidArgument WrongType(const std::string& bag_path, const rosbag::MessageInstance& m, const char* expected) {
  return core::InvalidArgument("recording '" + bag_path + "': " + m.getTopic() + " (" + m.getDataType() +
                               ", expected " + expected + ")");
}

// Each message on the topics, in record order. A bag cut short or corrupt inside a chunk (a crashed logger, a copy
// that did not finish) is refused naming the bag, as one that cannot be opened is.
template <typename F>
void ForEachMessage(rosbag::Bag& bag, const std::string& bag_path, const std::vector<std::string>& topics, F&& f) {
  try {
    for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(topics))) f(m);
  } catch (const ros::Exception& e) {  // rosbag's format errors and a message that overruns its record
    throw std::runtime_error("cannot read recording bag '" + bag_path + "': " + e.what());
  }
}

}  // namespace

diagnosis::PlateRecording ReadPlateRecording(const std::string& bag_path) {
  rosbag::Bag bag = OpenForReading(bag_path);
  diagnosis::PlateRecording r;
  r.source = bag_path;
  r.command_N.topic = "/plate/command";
  r.position_m.topic = "/plate/pose";
  diagnosis::Stream terrain;
  terrain.topic = "/plate/terrain_wrench";
  const std::vector<std::string> topics{r.command_N.topic, r.position_m.topic, terrain.topic,
                                        "/granular_hopper/config"};
  ForEachMessage(bag, bag_path, topics, [&](const rosbag::MessageInstance& m) {
    const std::string& topic = m.getTopic();
    if (topic == "/granular_hopper/config") {
      if (auto s = m.instantiate<std_msgs::String>(); s && r.config_yaml.empty()) r.config_yaml = s->data;
      return;
    }
    if (topic == r.position_m.topic) {
      auto p = m.instantiate<geometry_msgs::PoseStamped>();
      if (!p) throw WrongType(bag_path, m, "geometry_msgs/PoseStamped");
      r.position_m.t_s.push_back(p->header.stamp.toSec());
      r.position_m.v.emplace_back(p->pose.position.x, p->pose.position.y, p->pose.position.z);
      return;
    }
    auto w = m.instantiate<geometry_msgs::WrenchStamped>();
    if (!w) throw WrongType(bag_path, m, "geometry_msgs/WrenchStamped");
    diagnosis::Stream& s = topic == r.command_N.topic ? r.command_N : terrain;
    s.t_s.push_back(w->header.stamp.toSec());
    s.v.push_back(FromVector3Msg(w->wrench.force));
  });
  if (r.command_N.t_s.empty() && HasHopTopics(bag)) {
    throw core::InvalidArgument("recording '" + bag_path + "' is a robot hop (/hopper/... topics), not a plate trial");
  }
  for (const diagnosis::Stream* s : {&r.command_N, &r.position_m}) {
    if (s->t_s.empty()) {
      throw core::InvalidArgument("recording '" + bag_path + "' has no " + s->topic +
                                  " (required: /plate/command and /plate/pose)");
    }
  }
  if (!terrain.t_s.empty()) r.terrain_N = std::move(terrain);
  return r;
}

namespace {

ros::Time StampOf(double t_s, const diagnosis::Stream& s) {
  // rosbag refuses a record time below ros::TIME_MIN (1 ns): checked here, before the bag is opened.
  if (!std::isfinite(t_s) || t_s < ros::TIME_MIN.toSec()) {
    throw core::InvalidArgument("recording stream " + s.topic + ": stamp " + core::FormatNumber(t_s) +
                                " s cannot be written to a bag (expected a finite time >= " +
                                core::FormatNumber(ros::TIME_MIN.toSec()) + " s: a bag holds no record at time 0)");
  }
  return ros::Time(t_s);
}

}  // namespace

void WritePlateRecording(const std::string& bag_path, const diagnosis::PlateRecording& r, const std::string& frame_id) {
  // Checked before the bag is opened, so that a bad recording leaves no file behind.
  for (const diagnosis::Stream* s : {&r.command_N, &r.position_m, r.terrain_N ? &*r.terrain_N : nullptr}) {
    if (!s) continue;
    for (double t : s->t_s) StampOf(t, *s);
  }
  BagWriter bag(bag_path);
  if (!r.config_yaml.empty() && !r.command_N.t_s.empty()) {
    std_msgs::String config;
    config.data = r.config_yaml;
    bag.Write("/granular_hopper/config", StampOf(r.command_N.t_s.front(), r.command_N), config);
  }
  auto wrenches = [&](const diagnosis::Stream& s) {
    for (std::size_t i = 0; i < s.size(); ++i) {
      geometry_msgs::WrenchStamped w;
      w.header.stamp = StampOf(s.t_s[i], s);
      w.header.frame_id = frame_id;
      w.wrench.force = ToVector3Msg(s.v[i]);
      bag.Write(s.topic, w.header.stamp, w);
    }
  };
  wrenches(r.command_N);
  if (r.terrain_N) wrenches(*r.terrain_N);
  for (std::size_t i = 0; i < r.position_m.size(); ++i) {
    geometry_msgs::PoseStamped p;
    p.header.stamp = StampOf(r.position_m.t_s[i], r.position_m);
    p.header.frame_id = frame_id;
    p.pose.position.x = r.position_m.v[i].x();
    p.pose.position.y = r.position_m.v[i].y();
    p.pose.position.z = r.position_m.v[i].z();
    p.pose.orientation.w = 1.0;
    bag.Write(r.position_m.topic, p.header.stamp, p);
  }
  bag.Close();
}

namespace {

// (x, z, pitch): the pose's x axis projected on the x-z plane gives the planar angle, counter-clockwise from x
// towards z (a nose-up pitch, REP 103's negative rotation about y).
Eigen::Vector3d PlanarPose(const geometry_msgs::Pose& p) {
  const Eigen::Quaterniond q(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
  // A logger normalises its quaternions; one far from unit length (all zeros: an orientation never filled in) is no
  // rotation, and reading it as the identity would hide that.
  const double n = q.norm();
  if (!(std::abs(n - 1.0) <= 0.01)) {
    throw core::InvalidArgument("orientation (" + core::FormatNumber(q.w()) + ", " + core::FormatNumber(q.x()) + ", " +
                                core::FormatNumber(q.y()) + ", " + core::FormatNumber(q.z()) + ") has norm " +
                                core::FormatNumber(n) + ": expected a unit quaternion (norm within 1 +/- 0.01)");
  }
  const Eigen::Vector3d x_axis = q.normalized() * Eigen::Vector3d::UnitX();
  return {p.position.x, p.position.z, std::atan2(x_axis.z(), x_axis.x())};
}

diagnosis::HopKickoff KickoffOf(const granular_hopper::KickoffProfile& msg, double t_s) {
  diagnosis::HopKickoff k;
  k.t_s = t_s;
  k.angle_rad = msg.angle;
  if (msg.drive > granular_hopper::KickoffProfile::DRIVE_SPRING)
    throw core::InvalidArgument("/kickoff at t = " + core::FormatShort(t_s, 13) + " s: drive " +
                                std::to_string(msg.drive) +
                                " is none of DRIVE_DEFAULT (0), DRIVE_FORCE_PROFILE (1), "
                                "DRIVE_SPRING (2)");
  k.drive = static_cast<diagnosis::HopKickoff::Drive>(msg.drive);
  if (k.drive != diagnosis::HopKickoff::Drive::kSpring) {
    try {
      k.profile = FromMsg(msg);
    } catch (const core::InvalidArgument&) {
      // DRIVE_DEFAULT of a spring robot carries no profile; one that needs it is refused when re-simulated.
      if (k.drive == diagnosis::HopKickoff::Drive::kForceProfile) throw;
    }
  }
  return k;
}

}  // namespace

bool IsHopRecording(const std::string& bag_path) {
  rosbag::Bag bag = OpenForReading(bag_path);
  return HasHopTopics(bag);
}

diagnosis::HopRecording ReadHopRecording(const std::string& bag_path) {
  rosbag::Bag bag = OpenForReading(bag_path);
  diagnosis::HopRecording r;
  r.source = bag_path;
  r.leg_command_N.topic = kLegCommand;
  diagnosis::Stream body{kBodyPose, {}, {}}, foot{kFootPose, {}, {}}, wrench{kFootWrench, {}, {}}, imu{kImu, {}, {}};
  const std::vector<std::string> topics{kBodyPose,    kFootPose,   kFootWrench, kImu,
                                        kJointStates, kLegCommand, kKickoff,    kConfig};
  auto wrong = [&](const rosbag::MessageInstance& m, const char* expected) { return WrongType(bag_path, m, expected); };
  ForEachMessage(bag, bag_path, topics, [&](const rosbag::MessageInstance& m) {
    const std::string& topic = m.getTopic();
    const double t_rec = m.getTime().toSec();
    if (topic == kConfig) {
      if (auto s = m.instantiate<std_msgs::String>(); s && r.config_yaml.empty()) r.config_yaml = s->data;
    } else if (topic == kKickoff) {
      auto k = m.instantiate<granular_hopper::KickoffProfile>();
      if (!k) throw wrong(m, "granular_hopper/KickoffProfile");
      try {
        r.kickoffs.push_back(KickoffOf(*k, t_rec));
      } catch (const core::InvalidArgument& e) {
        throw core::InvalidArgument("recording '" + bag_path + "': " + e.what());
      }
    } else if (topic == kLegCommand) {
      auto c = m.instantiate<granular_hopper::LegCommand>();
      if (!c) throw wrong(m, "granular_hopper/LegCommand");
      r.leg_command_N.t_s.push_back(t_rec);
      r.leg_command_N.v.emplace_back(c->leg_force, 0.0, 0.0);
    } else if (topic == kJointStates) {
      auto j = m.instantiate<sensor_msgs::JointState>();
      if (!j) throw wrong(m, "sensor_msgs/JointState");
      const double t = j->header.stamp.toSec();
      if (j->position.empty()) return;  // velocities or efforts only: no position to read
      if (j->position.size() != j->name.size())
        throw core::InvalidArgument("recording '" + bag_path + "' " + kJointStates +
                                    " at t = " + core::FormatShort(t, 13) + " s: " + std::to_string(j->name.size()) +
                                    " names but " + std::to_string(j->position.size()) + " positions");
      for (std::size_t i = 0; i < j->name.size(); ++i) {
        diagnosis::Stream& js = r.joints[j->name[i]];
        js.topic = std::string(kJointStates) + " " + j->name[i];
        js.t_s.push_back(t);
        js.v.emplace_back(j->position[i], 0.0, 0.0);
      }
    } else if (topic == kImu) {
      auto u = m.instantiate<sensor_msgs::Imu>();
      if (!u) throw wrong(m, "sensor_msgs/Imu");
      imu.t_s.push_back(u->header.stamp.toSec());
      try {
        imu.v.push_back(FromImuMsg(*u).AsVector());
      } catch (const core::InvalidArgument& e) {
        throw core::InvalidArgument("recording '" + bag_path + "' " + kImu +
                                    " at t = " + core::FormatShort(u->header.stamp.toSec(), 13) + " s: " + e.what());
      }
    } else if (topic == kFootWrench) {
      auto w = m.instantiate<geometry_msgs::WrenchStamped>();
      if (!w) throw wrong(m, "geometry_msgs/WrenchStamped");
      wrench.t_s.push_back(w->header.stamp.toSec());
      // The planar moment is counter-clockwise in x-z: a moment about -y.
      wrench.v.emplace_back(w->wrench.force.x, w->wrench.force.z, -w->wrench.torque.y);
    } else {
      auto p = m.instantiate<geometry_msgs::PoseStamped>();
      if (!p) throw wrong(m, "geometry_msgs/PoseStamped");
      diagnosis::Stream& s = topic == kBodyPose ? body : foot;
      s.t_s.push_back(p->header.stamp.toSec());
      try {
        s.v.push_back(PlanarPose(p->pose));
      } catch (const core::InvalidArgument& e) {
        throw core::InvalidArgument("recording '" + bag_path + "' " + topic +
                                    " at t = " + core::FormatShort(p->header.stamp.toSec(), 13) + " s: " + e.what());
      }
    }
  });
  if (body.t_s.empty() && imu.t_s.empty()) {
    throw core::InvalidArgument("recording '" + bag_path + "' has neither " + std::string(kBodyPose) + " nor " + kImu +
                                " (one of them is required for a robot hop, and /kickoff; /hopper/foot_pose, "
                                "/hopper/foot_wrench, /joint_states and /hopper/leg_command are optional)");
  }
  if (r.kickoffs.empty()) {
    throw core::InvalidArgument("recording '" + bag_path + "' has no " + std::string(kKickoff) +
                                ": a hop is aligned on its release, the kick-off command's record time");
  }
  if (!body.t_s.empty()) r.body_pose = std::move(body);
  if (!foot.t_s.empty()) r.foot_pose = std::move(foot);
  if (!wrench.t_s.empty()) r.foot_wrench = std::move(wrench);
  if (!imu.t_s.empty()) r.imu = std::move(imu);
  return r;
}

void WriteHopRecording(const std::string& bag_path, const diagnosis::HopRecording& r, const std::string& frame_id,
                       const std::string& imu_frame_id) {
  diagnosis::Stream kicks{kKickoff, {}, {}};
  for (const auto& k : r.kickoffs) kicks.t_s.push_back(k.t_s);
  const diagnosis::Stream* k = &kicks;
  for (const diagnosis::Stream* s :
       {r.body_pose ? &*r.body_pose : nullptr, &r.leg_command_N, k, r.foot_pose ? &*r.foot_pose : nullptr,
        r.foot_wrench ? &*r.foot_wrench : nullptr, r.imu ? &*r.imu : nullptr}) {
    if (!s) continue;
    for (double t : s->t_s) StampOf(t, *s);
  }
  for (const auto& [name, js] : r.joints) {
    for (double t : js.t_s) StampOf(t, js);
  }
  BagWriter bag(bag_path);
  // The model's config first, at the earliest stamp of the motion's streams.
  const diagnosis::Stream* first = r.body_pose ? &*r.body_pose : r.imu ? &*r.imu : nullptr;
  if (!r.config_yaml.empty() && first && first->size() > 0) {
    std_msgs::String config;
    config.data = r.config_yaml;
    bag.Write(kConfig, StampOf(first->t_s.front(), *first), config);
  }
  for (const diagnosis::HopKickoff& k : r.kickoffs) {
    std_msgs::Header h;
    h.stamp = StampOf(k.t_s, kicks);
    granular_hopper::KickoffProfile msg;
    if (k.profile) msg = ToMsg(*k.profile, h);
    msg.header = h;
    msg.angle = k.angle_rad;
    msg.drive = static_cast<std::uint8_t>(k.drive);
    bag.Write(kKickoff, h.stamp, msg);
  }
  for (std::size_t i = 0; i < r.leg_command_N.size(); ++i) {
    granular_hopper::LegCommand c;
    c.header.stamp = StampOf(r.leg_command_N.t_s[i], r.leg_command_N);
    c.leg_force = r.leg_command_N.v[i].x();
    bag.Write(kLegCommand, c.header.stamp, c);
  }
  auto poses = [&](const diagnosis::Stream& s) {
    for (std::size_t i = 0; i < s.size(); ++i) {
      geometry_msgs::PoseStamped p;
      p.header.stamp = StampOf(s.t_s[i], s);
      p.header.frame_id = frame_id;
      p.pose = ToPoseMsg({granular_hopper::robot::Vec2(s.v[i].x(), s.v[i].y()), s.v[i].z()});
      bag.Write(s.topic, p.header.stamp, p);
    }
  };
  if (r.body_pose) poses(*r.body_pose);
  if (r.foot_pose) poses(*r.foot_pose);
  if (r.foot_wrench) {
    for (std::size_t i = 0; i < r.foot_wrench->size(); ++i) {
      geometry_msgs::WrenchStamped w;
      w.header.stamp = StampOf(r.foot_wrench->t_s[i], *r.foot_wrench);
      w.header.frame_id = frame_id;
      w.wrench.force.x = r.foot_wrench->v[i].x();
      w.wrench.force.z = r.foot_wrench->v[i].y();
      w.wrench.torque.y = -r.foot_wrench->v[i].z();
      bag.Write(kFootWrench, w.header.stamp, w);
    }
  }
  for (const auto& [name, js] : r.joints) {
    for (std::size_t i = 0; i < js.size(); ++i) {
      sensor_msgs::JointState m;
      m.header.stamp = StampOf(js.t_s[i], js);
      m.name = {name};
      m.position = {js.v[i].x()};
      bag.Write(kJointStates, m.header.stamp, m);
    }
  }
  if (r.imu) {
    for (std::size_t i = 0; i < r.imu->size(); ++i) {
      std_msgs::Header h;
      h.stamp = StampOf(r.imu->t_s[i], *r.imu);
      h.frame_id = imu_frame_id;
      robot::ImuReading u;
      u.f_B_mps2 = robot::Vec2(r.imu->v[i].x(), r.imu->v[i].y());
      u.w_B_radps = r.imu->v[i].z();
      bag.Write(kImu, h.stamp, ToImuMsg(u, h));
    }
  }
  bag.Close();
}

RecordingBags ReadRecordingBags(const std::vector<std::string>& bag_paths, double dt_s) {
  RecordingBags out;
  for (const std::string& b : bag_paths) {
    if (IsHopRecording(b)) {
      out.hops.push_back(ReadHopRecording(b));
      if (out.config_yaml.empty()) out.config_yaml = out.hops.back().config_yaml;
    } else {
      const diagnosis::PlateRecording r = ReadPlateRecording(b);
      out.plate_trials.push_back(diagnosis::Align(r, dt_s));
      if (out.config_yaml.empty()) out.config_yaml = r.config_yaml;
    }
  }
  if (!out.hops.empty() && !out.plate_trials.empty()) {
    throw core::InvalidArgument("the bags mix robot hops and plate trials ('" + out.hops.front().source + "' and '" +
                                out.plate_trials.front().source + "'): diagnose each kind on its own");
  }
  return out;
}

}  // namespace granular_hopper_ros
