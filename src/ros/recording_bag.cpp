#include "granular_hopper/ros/recording_bag.h"

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/WrenchStamped.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <std_msgs/String.h>

#include <cmath>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/ros/bag_writer.h"
#include "granular_hopper/ros/conversions.h"

namespace granular_hopper_ros {

namespace diagnosis = granular_hopper::diagnosis;

diagnosis::PlateRecording ReadPlateRecording(const std::string& bag_path) {
  rosbag::Bag bag;
  try {
    bag.open(bag_path, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    throw std::runtime_error("cannot read recording bag '" + bag_path + "': " + e.what());
  }
  diagnosis::PlateRecording r;
  r.source = bag_path;
  r.command_N.topic = "/plate/command";
  r.position_m.topic = "/plate/pose";
  diagnosis::Stream terrain;
  terrain.topic = "/plate/terrain_wrench";
  bool wrong_type = false;
  std::string wrong_topic;
  const std::vector<std::string> topics{r.command_N.topic, r.position_m.topic, terrain.topic,
                                        "/granular_hopper/config"};
  for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(topics))) {
    const std::string& topic = m.getTopic();
    if (topic == "/granular_hopper/config") {
      if (auto s = m.instantiate<std_msgs::String>(); s && r.config_yaml.empty()) r.config_yaml = s->data;
      continue;
    }
    if (topic == r.position_m.topic) {
      auto p = m.instantiate<geometry_msgs::PoseStamped>();
      if (!p) {
        wrong_type = true;
        wrong_topic = topic + " (" + m.getDataType() + ", expected geometry_msgs/PoseStamped)";
        break;
      }
      r.position_m.t_s.push_back(p->header.stamp.toSec());
      r.position_m.v.emplace_back(p->pose.position.x, p->pose.position.y, p->pose.position.z);
      continue;
    }
    auto w = m.instantiate<geometry_msgs::WrenchStamped>();
    if (!w) {
      wrong_type = true;
      wrong_topic = topic + " (" + m.getDataType() + ", expected geometry_msgs/WrenchStamped)";
      break;
    }
    diagnosis::Stream& s = topic == r.command_N.topic ? r.command_N : terrain;
    s.t_s.push_back(w->header.stamp.toSec());
    s.v.push_back(FromVector3Msg(w->wrench.force));
  }
  if (wrong_type) throw core::InvalidArgument("recording '" + bag_path + "': " + wrong_topic);
  if (r.command_N.t_s.empty()) {
    // A hop recording is documented (README "Recordings") but not yet diagnosed; say so rather than "no topic".
    rosbag::View hop(bag, rosbag::TopicQuery(std::vector<std::string>{"/hopper/foot_wrench", "/hopper/body_pose"}));
    if (hop.size() > 0) {
      throw core::InvalidArgument("recording '" + bag_path +
                                  "' is a robot hop (/hopper/... topics): the diagnosis reads plate trials "
                                  "(/plate/command, /plate/pose) only so far");
    }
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

}  // namespace granular_hopper_ros
