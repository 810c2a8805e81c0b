#include "granular_hopper/ros/kickoff_results.h"

#include <array>

namespace granular_hopper_ros {

using granular_hopper::KickoffResult;

std::string KickoffFieldOf(const std::string& message) {
  const std::string prefix = "kick-off ";
  if (message.rfind(prefix, 0) != 0) return "";
  const std::string rest = message.substr(prefix.size());
  // "kick-off sampled profile: times has ..." is about the samples' times.
  static const std::array<std::pair<const char*, const char*>, 7> kFields{{{"f_max", "f_max"},
                                                                           {"t_end", "t_end"},
                                                                           {"angle", "angle"},
                                                                           {"drive", "drive"},
                                                                           {"times", "times"},
                                                                           {"forces", "forces"},
                                                                           {"sampled profile", "times"}}};
  for (const auto& [word, field] : kFields) {
    const std::size_t n = std::char_traits<char>::length(word);
    if (rest.compare(0, n, word) == 0 && (rest.size() == n || std::string(" [=:").find(rest[n]) != std::string::npos))
      return field;
  }
  return "";
}

KickoffResults::KickoffResults(ros::NodeHandle& nh, BagWriter* bag)
    : pub_(nh.advertise<KickoffResult>("kickoff_result", 100)), bag_(bag) {}

void KickoffResults::Publish(const granular_hopper::KickoffProfile& command, std::uint8_t status, std::uint32_t trial,
                             std::uint32_t queued_ahead, const std::string& reason, const ros::Time& stamp) {
  KickoffResult r;
  r.header.stamp = stamp;
  r.status = status;
  r.trial = trial;
  r.queued_ahead = queued_ahead;
  if (status == KickoffResult::REFUSED) r.field = KickoffFieldOf(reason);
  r.reason = reason;
  r.command = command;
  pub_.publish(r);
  if (bag_) bag_->Write(pub_.getTopic(), stamp, r);
}

void KickoffResults::Accepted(const granular_hopper::KickoffProfile& command, std::uint32_t queued_ahead,
                              const ros::Time& stamp) {
  Publish(command, KickoffResult::ACCEPTED, 0, queued_ahead, "", stamp);
}

void KickoffResults::Refused(const granular_hopper::KickoffProfile& command, const std::string& reason,
                             const ros::Time& stamp) {
  Publish(command, KickoffResult::REFUSED, 0, 0, reason, stamp);
}

void KickoffResults::Started(const granular_hopper::KickoffProfile& command, std::uint32_t trial,
                             const ros::Time& stamp) {
  Publish(command, KickoffResult::STARTED, trial, 0, "", stamp);
}

void KickoffResults::Finished(const granular_hopper::KickoffProfile& command, std::uint32_t trial,
                              const std::string& summary, const ros::Time& stamp) {
  Publish(command, KickoffResult::FINISHED, trial, 0, summary, stamp);
}

void KickoffResults::Failed(const granular_hopper::KickoffProfile& command, std::uint32_t trial,
                            const std::string& reason, const ros::Time& stamp) {
  Publish(command, KickoffResult::FAILED, trial, 0, reason, stamp);
}

}  // namespace granular_hopper_ros
