// The simulator node: owns sim time, runs plate trials on the configured terrain backend, publishes and records.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include <ros/ros.h>

#include <granular_hopper/KickoffProfile.h>

#include "granular_hopper/core/plate_backend.h"
#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/plate_scenario.h"
#include "granular_hopper/ros/bag_writer.h"
#include "granular_hopper/ros/kickoff_results.h"
#include "granular_hopper/ros/plate_topics.h"
#include "granular_hopper/ros/sim_clock.h"

namespace granular_hopper_ros {

namespace core = granular_hopper::core;

/// A command waiting for its trial; start_ns is set for replayed commands (their recorded start).
struct PendingTrial {
  granular_hopper::KickoffProfile msg;
  core::KickoffProfile profile;
  std::optional<std::int64_t> start_ns;
};

struct TerrainSimOptions {
  granular_hopper::PlateScenario scenario;
  std::string scenario_source;  // where the scenario came from, for logs
  std::string bag_path;         // empty: no recording
  std::string replay_bag;       // non-empty: run the commands recorded there, then exit
  std::string replay_topic = "/kickoff";
  double rate = 0.0;                // real-time factor; 0 = as fast as possible
  double particles_rate_hz = 50.0;  // sim-time rate of /terrain/particles for backends with grains; 0: never
  double start_time_s = 1.0;        // sim time of the first /clock (never 0: ROS reads 0 as "no time yet")
  int max_trials = 0;               // stop after this many trials; 0 = keep serving commands
  FrameIds frames;
  bool end_launch = false;  // at a normal end, shut the parent roslaunch down (see launch_end.h)
};

/// Reads ~config (a scenario, normally rosparam-loaded from config/*.yaml) and the node's other parameters.
/// Throws granular_hopper::core::InvalidArgument (ConfigError) naming the bad parameter.
TerrainSimOptions ReadTerrainSimOptions(const ros::NodeHandle& pnh);

class TerrainSim {
 public:
  /// Opens the bag (throws std::runtime_error if it cannot be written) and advertises every topic.
  TerrainSim(ros::NodeHandle nh, TerrainSimOptions options);
  /// Serves trials until max_trials, the end of a replay, or RequestStop(). Returns the process exit code.
  int Run();

 private:
  void OnCommand(const granular_hopper::KickoffProfile::ConstPtr& msg);
  void LoadReplay();
  void RunTrial(PendingTrial pending);
  void LogSummary(const core::PlateTrial& trial, std::uint32_t index) const;

  ros::NodeHandle nh_;
  TerrainSimOptions options_;
  SimClock clock_;
  std::unique_ptr<BagWriter> bag_;
  std::unique_ptr<PlateTopics> topics_;
  std::unique_ptr<KickoffResults> results_;
  std::unique_ptr<core::PlateBackend> backend_;
  ros::Subscriber command_sub_;
  std::deque<PendingTrial> queue_;
  std::uint32_t trials_done_ = 0;
  bool failed_ = false;
  bool running_ = false;  // a trial is under way (commands accepted now wait behind it)
};

}  // namespace granular_hopper_ros
