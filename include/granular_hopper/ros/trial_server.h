// The part of the simulator node that the plate and the robot share: sim time, the bag, the queue of kick-off
// commands (served from /kickoff, or replayed from a bag at their recorded times), the answers on /kickoff_result,
// the config topic, max_trials and the exit status. What a trial is belongs to a TrialRunner.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <ros/ros.h>

#include <granular_hopper/KickoffProfile.h>

#include "granular_hopper/ros/bag_writer.h"
#include "granular_hopper/ros/kickoff_results.h"
#include "granular_hopper/ros/sim_clock.h"

namespace granular_hopper_ros {

/// A command waiting for its trial; start_ns is set for replayed commands (their recorded start).
struct QueuedCommand {
  granular_hopper::KickoffProfile msg;
  std::optional<std::int64_t> start_ns;
};

/// How a trial ended.
struct TrialEnd {
  enum class Kind { kFinished, kFailed, kInterrupted, kRefused };
  Kind kind = Kind::kFinished;
  std::string text;  // finished: a one-line summary; otherwise why
};

/// One kind of trial (a plate intrusion, a robot hop) on the server's clock and bag.
class TrialRunner {
 public:
  virtual ~TrialRunner() = default;
  /// Advertises the runner's topics, recording to bag (null: none). Called once the model is built and the bag open,
  /// so that a bad model never leaves a bag behind.
  virtual void Advertise(ros::NodeHandle& nh, BagWriter* bag) = 0;
  /// Checks a command as it arrives; throws core::InvalidArgument naming the field. Returns it in words, for logs.
  virtual std::string Check(const granular_hopper::KickoffProfile& msg) const = 0;
  /// Runs the trial of an accepted command from the clock's current time. Calls started() once the trial is set up
  /// (the server then records the command and answers STARTED); a trial refused before that returns kRefused.
  virtual TrialEnd Run(const granular_hopper::KickoffProfile& msg, std::uint32_t trial,
                       const std::function<void()>& started) = 0;
  /// While no trial runs, every 0.1 s of sim time: the resting state (tf), so rviz keeps its frames.
  virtual void PublishIdle(const ros::Time& stamp) = 0;
  /// The effective scenario as YAML, published (latched) and recorded on /granular_hopper/config.
  virtual std::string ConfigYaml() const = 0;
};

/// The commands and the model a bag holds, for a replay.
struct ReplayLog {
  std::vector<QueuedCommand> commands;  // at their recorded record times
  std::string config_yaml;              // the first /granular_hopper/config; empty if none
};
/// Reads them; throws std::runtime_error naming the bag if it cannot be read.
ReplayLog ReadReplayBag(const std::string& path, const std::string& command_topic);

struct TrialServerOptions {
  std::string bag_path;       // empty: no recording
  double rate = 0.0;          // real-time factor; 0 = as fast as possible
  double start_time_s = 1.0;  // sim time of the first /clock (never 0: ROS reads 0 as "no time yet")
  int max_trials = 0;         // stop after this many trials; 0 = keep serving commands
  bool end_launch = false;    // at a normal end, shut the parent roslaunch down (see launch_end.h)
};
/// The private parameters both simulators read for the server: ~bag, ~rate, ~start_time, ~max_trials, ~end_launch.
const std::set<std::string>& TrialServerParams();
/// Reads them; throws core::ConfigError naming the bad one.
TrialServerOptions ReadTrialServerOptions(const ros::NodeHandle& pnh);
/// A DEM bed can take minutes to prepare the first time (then it comes from the cache): logs how it goes, at most
/// every 5 s of wall time.
std::function<void(const std::string& phase, double fraction, double ke_per_grain)> BedPreparationLog();

class TrialServer {
 public:
  /// Starts sim time; the bag is opened by Serve().
  TrialServer(ros::NodeHandle nh, TrialServerOptions options);
  SimClock& clock() { return clock_; }
  /// Instead of serving /kickoff: run these commands at their recorded start times, then stop.
  void Replay(std::vector<QueuedCommand> commands, const std::string& source);
  /// Opens the bag (throws std::runtime_error if it cannot be written), has the runner advertise, and serves trials
  /// until max_trials, the end of a replay, or core::RequestStop() (SIGINT); closes the bag. Returns the process exit
  /// status: 1 if a trial failed, kMasterRestartedExit if the ROS master was restarted (a new master does not know this
  /// node, so nobody could reach its topics: it exits so that respawn="true" brings it back registered).
  int Serve(TrialRunner& runner);
  static constexpr int kMasterRestartedExit = 2;

 private:
  void OnKickoff(const granular_hopper::KickoffProfile::ConstPtr& msg);
  void RunNext(QueuedCommand next);
  /// While idle, once a second of wall time: false while the master that knows this node answers (or, gone, until
  /// one answers again); true once a master answers that does not know it (restarted).
  bool MasterRestarted();

  ros::NodeHandle nh_;
  TrialServerOptions options_;
  SimClock clock_;
  std::unique_ptr<BagWriter> bag_;
  std::unique_ptr<KickoffResults> results_;
  ros::Publisher config_pub_;
  ros::Subscriber kickoff_sub_;
  std::string kickoff_topic_;
  TrialRunner* runner_ = nullptr;
  std::deque<QueuedCommand> queue_;
  std::optional<std::string> replay_source_;
  std::uint32_t trials_done_ = 0;
  bool failed_ = false;
  bool running_ = false;  // a trial is under way (commands accepted now wait behind it)
  ros::WallTime last_master_check_;
  bool master_gone_ = false;
};

}  // namespace granular_hopper_ros
