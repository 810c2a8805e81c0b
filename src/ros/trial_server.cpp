#include "granular_hopper/ros/trial_server.h"
#include "granular_hopper/core/stop.h"

#include <ros/master.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <std_msgs/String.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/ros/conversions.h"
#include "granular_hopper/ros/params.h"

namespace granular_hopper_ros {

namespace {
const char* kConfigTopic = "/granular_hopper/config";
}  // namespace

const std::set<std::string>& TrialServerParams() {
  static const std::set<std::string> params{"bag", "rate", "start_time", "max_trials", "end_launch"};
  return params;
}

std::function<void(const std::string&, double, double)> BedPreparationLog() {
  auto last_note = std::make_shared<ros::WallTime>(ros::WallTime::now());
  auto last_phase = std::make_shared<std::string>();
  // One line as each phase starts (the first is the estimate of memory and time), then one every 5 s.
  return [last_note, last_phase](const std::string& phase, double fraction, double ke_per_grain) {
    if (phase == *last_phase && (ros::WallTime::now() - *last_note).toSec() < 5.0) return;
    *last_note = ros::WallTime::now();
    *last_phase = phase;
    ROS_INFO("terrain_sim: preparing the bed: %s %.0f%%, kinetic energy %.3g J per grain", phase.c_str(),
             100.0 * fraction, ke_per_grain);
  };
}

TrialServerOptions ReadTrialServerOptions(const ros::NodeHandle& pnh) {
  using core::Interval;
  TrialServerOptions o;
  o.bag_path = GetString(pnh, "bag", "", true);
  o.rate = GetDouble(pnh, "rate", o.rate, Interval::Closed(0.0, 1e6), "");
  o.start_time_s = GetDouble(pnh, "start_time", o.start_time_s, Interval{0.0, 4.0e9, true, false}, "s");
  o.max_trials = GetInt(pnh, "max_trials", o.max_trials, 0, 1000000);
  o.end_launch = GetBool(pnh, "end_launch", o.end_launch);
  return o;
}

ReplayLog ReadReplayBag(const std::string& path, const std::string& command_topic) {
  rosbag::Bag in;
  try {
    in.open(path, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    throw std::runtime_error("cannot read replay bag '" + path + "': " + e.what());
  }
  ReplayLog log;
  for (const rosbag::MessageInstance& m : rosbag::View(in, rosbag::TopicQuery({kConfigTopic, command_topic}))) {
    if (m.getTopic() == kConfigTopic) {
      if (auto s = m.instantiate<std_msgs::String>(); s && log.config_yaml.empty()) log.config_yaml = s->data;
      continue;
    }
    if (const auto cmd = m.instantiate<granular_hopper::KickoffProfile>()) {
      log.commands.push_back({*cmd, ToNanoseconds(m.getTime())});
    }
  }
  return log;
}

TrialServer::TrialServer(ros::NodeHandle nh, TrialServerOptions options)
    : nh_(nh), options_(std::move(options)), clock_(nh_, options_.rate, options_.start_time_s) {
  kickoff_topic_ = nh_.resolveName("kickoff");
}

void TrialServer::Replay(std::vector<QueuedCommand> commands, const std::string& source) {
  queue_.assign(commands.begin(), commands.end());
  replay_source_ = source;
}

void TrialServer::OnKickoff(const granular_hopper::KickoffProfile::ConstPtr& msg) {
  try {
    const std::string what = runner_->Check(*msg);
    ROS_INFO("terrain_sim: accepted kick-off: %s", what.c_str());
    results_->Accepted(*msg, static_cast<std::uint32_t>(queue_.size()) + (running_ ? 1 : 0), clock_.Now());
    queue_.push_back({*msg, std::nullopt});
  } catch (const core::InvalidArgument& e) {
    ROS_ERROR("terrain_sim: refused kick-off command: %s", e.what());
    results_->Refused(*msg, e.what(), clock_.Now());
  }
}

void TrialServer::RunNext(QueuedCommand next) {
  const std::uint32_t index = trials_done_ + 1;
  std::int64_t start_ns = clock_.now_ns();
  if (next.start_ns) {
    if (*next.start_ns >= start_ns) {
      start_ns = *next.start_ns;
    } else {
      ROS_WARN("terrain_sim: recorded start %.6f s is before the current sim time %.6f s; starting now",
               *next.start_ns * 1e-9, start_ns * 1e-9);
    }
  }
  clock_.Set(start_ns);
  running_ = true;
  // Recorded at the time its trial starts: a replay reads the start back from there.
  const auto started = [&] {
    if (bag_) bag_->Write(kickoff_topic_, clock_.Now(), next.msg, /*sealed=*/true);
    results_->Started(next.msg, index, clock_.Now());
  };
  TrialEnd end;
  try {
    end = runner_->Run(next.msg, index, started);
  } catch (...) {
    running_ = false;
    throw;
  }
  running_ = false;
  switch (end.kind) {
    case TrialEnd::Kind::kFinished:
      ++trials_done_;
      results_->Finished(next.msg, index, end.text, clock_.Now());
      break;
    case TrialEnd::Kind::kFailed:
      ++trials_done_;
      failed_ = true;
      results_->Failed(next.msg, index, end.text, clock_.Now());
      break;
    case TrialEnd::Kind::kInterrupted:
      results_->Failed(next.msg, index, end.text, clock_.Now());
      break;
    case TrialEnd::Kind::kRefused:
      results_->Refused(next.msg, end.text, clock_.Now());
      break;
  }
}

bool TrialServer::MasterRestarted() {
  const ros::WallTime now = ros::WallTime::now();
  if ((now - last_master_check_).toSec() < 1.0) return false;
  last_master_check_ = now;
  if (!ros::master::check()) {
    if (!master_gone_) {
      ROS_WARN("terrain_sim: the ROS master at %s does not answer; serving nobody until it is back",
               ros::master::getURI().c_str());
    }
    master_gone_ = true;
    return false;
  }
  XmlRpc::XmlRpcValue args, result, payload;
  args[0] = ros::this_node::getName();
  args[1] = ros::this_node::getName();
  if (ros::master::execute("lookupNode", args, result, payload, false)) {
    if (master_gone_) ROS_INFO("terrain_sim: the ROS master answers again");
    master_gone_ = false;
    return false;
  }
  ROS_ERROR(
      "terrain_sim: the ROS master at %s was restarted and does not know this node: no controller can reach its "
      "topics. Exiting with status %d (respawn=\"true\" in a launch file brings it back, registered)",
      ros::master::getURI().c_str(), kMasterRestartedExit);
  return true;
}

int TrialServer::Serve(TrialRunner& runner) {
  runner_ = &runner;
  if (!options_.bag_path.empty()) {
    bag_ = std::make_unique<BagWriter>(options_.bag_path);
    ROS_INFO("terrain_sim: recording to %s", bag_->path().c_str());
  }
  results_ = std::make_unique<KickoffResults>(nh_, bag_.get());
  config_pub_ = nh_.advertise<std_msgs::String>("granular_hopper/config", 1, /*latch=*/true);
  runner.Advertise(nh_, bag_.get());
  clock_.Set(clock_.now_ns());
  std_msgs::String config;
  config.data = runner.ConfigYaml();
  config_pub_.publish(config);
  if (bag_) bag_->Write(config_pub_.getTopic(), clock_.Now(), config, /*sealed=*/true);
  if (replay_source_) {
    // Checked as live commands are; a bad recorded one is skipped, not fatal.
    std::deque<QueuedCommand> valid;
    for (QueuedCommand& c : queue_) {
      try {
        runner.Check(c.msg);
        valid.push_back(std::move(c));
      } catch (const core::InvalidArgument& e) {
        ROS_ERROR("terrain_sim: skipping the recorded command at %.6f s in %s: %s", *c.start_ns * 1e-9,
                  replay_source_->c_str(), e.what());
      }
    }
    queue_ = std::move(valid);
    if (queue_.empty()) throw std::runtime_error("replay bag '" + *replay_source_ + "' holds no valid command");
    ROS_INFO("terrain_sim: replaying %zu command(s) from %s", queue_.size(), replay_source_->c_str());
  } else {
    kickoff_sub_ = nh_.subscribe("kickoff", 100, &TrialServer::OnKickoff, this);
  }
  bool restarted = false;
  last_master_check_ = ros::WallTime::now();
  while (!core::StopRequested() && ros::ok()) {
    ros::spinOnce();
    if (!queue_.empty()) {
      QueuedCommand next = std::move(queue_.front());
      queue_.pop_front();
      RunNext(std::move(next));
      if (options_.max_trials > 0 && static_cast<int>(trials_done_) >= options_.max_trials) {
        LetPublishersDrain();  // the last trial's final messages, before the node exits
        break;
      }
      continue;
    }
    if (replay_source_) break;
    if (MasterRestarted()) {
      restarted = true;
      break;
    }
    if (clock_.IdleTick()) runner.PublishIdle(clock_.Now());
  }
  if (bag_) {
    bag_->Close();
    ROS_INFO("terrain_sim: wrote %zu messages to %s", bag_->count(), bag_->path().c_str());
  }
  if (restarted) return kMasterRestartedExit;
  return failed_ ? 1 : 0;
}

}  // namespace granular_hopper_ros
