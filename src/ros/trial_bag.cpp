#include "granular_hopper/ros/trial_bag.h"

#include <std_msgs/String.h>
#include <tf2_msgs/TFMessage.h>

#include "granular_hopper/ros/bag_writer.h"
#include "granular_hopper/ros/conversions.h"

namespace granular_hopper_ros {

void WriteTrialBag(const std::string& path, const std::vector<core::PlateState>& states,
                   const core::KickoffProfile& profile, const std::string& config_yaml, double start_time_s,
                   const TrialBagFrames& frames) {
  BagWriter bag(path);
  const std::int64_t start_ns = SecondsToNanoseconds(start_time_s);
  std_msgs::Header h;
  h.stamp = ToRosTime(start_ns);
  h.frame_id = frames.world;
  std_msgs::String config;
  config.data = config_yaml;
  bag.Write("/granular_hopper/config", h.stamp, config);
  bag.Write("/kickoff", h.stamp, ToMsg(profile, h));
  const Eigen::Vector3d axis = profile.Axis_W();
  for (const core::PlateState& s : states) {
    h.stamp = ToRosTime(start_ns + SecondsToNanoseconds(s.t_s));
    bag.Write("/plate/command", h.stamp, ToCommandWrenchMsg(s, axis, h));
    bag.Write("/plate/pose", h.stamp, ToPoseMsg(s, h));
    bag.Write("/plate/terrain_wrench", h.stamp, ToTerrainWrenchMsg(s, h));
    bag.Write("/plate/contact", h.stamp, ToPlateContactMsg(s, h));
    bag.Write("/plate/twist", h.stamp, ToTwistMsg(s, h));
    tf2_msgs::TFMessage tf;
    tf.transforms.push_back(ToTransformMsg(s, h, frames.plate));
    bag.Write("/tf", h.stamp, tf);
  }
  bag.Close();
}

}  // namespace granular_hopper_ros
