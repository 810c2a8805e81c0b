// The simulator node in robot mode: the spring-driven hopper on the reduced-order terrain, serving kick-off
// commands on /kickoff, taking a rover controller's leg commands on /hopper/leg_command (free-running or in
// lockstep), publishing and recording. Chosen by terrain_sim_node when its config has a `robot` section.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include <ros/ros.h>

#include <granular_hopper/KickoffProfile.h>
#include <granular_hopper/LegCommand.h>

#include "granular_hopper/robot_scenario.h"
#include "granular_hopper/ros/bag_writer.h"
#include "granular_hopper/ros/kickoff_results.h"
#include "granular_hopper/ros/robot_topics.h"
#include "granular_hopper/ros/sim_clock.h"

namespace granular_hopper_ros {

struct HopperSimOptions {
  granular_hopper::RobotScenario scenario;
  std::string scenario_source;  // for logs
  std::string bag_path;         // empty: no recording
  double rate = 0.0;            // real-time factor; 0 = as fast as possible
  double start_time_s = 1.0;
  int max_trials = 0;  // 0 = keep serving kick-off commands
  // Lockstep: every control period the simulator publishes /hopper/state and waits (up to command_timeout of wall
  // time) for a LegCommand stamped with it. Free-running: commands apply at the next control period.
  bool lockstep = false;
  double control_period_s = 1.0e-3;
  double command_timeout_s = 1.0;
  double max_leg_force_N = 2000.0;
  std::string world_frame = "world";
  std::string tf_prefix;
  bool end_launch = false;  // at a normal end, shut the parent roslaunch down (see launch_end.h)
};

/// True when the node's config (~config or ~config_file) has a `robot` section.
bool HasRobotConfig(const ros::NodeHandle& pnh);
/// Throws core::ConfigError naming the bad parameter or config key.
HopperSimOptions ReadHopperSimOptions(const ros::NodeHandle& pnh);

class HopperSim {
 public:
  /// Loads the URDF, stands the robot at the default kick-off angle (a bad one throws) and advertises.
  HopperSim(ros::NodeHandle nh, HopperSimOptions options);
  /// Serves hops until max_trials or RequestStop(). Returns the process exit code.
  int Run();

 private:
  struct PendingHop {
    granular_hopper::KickoffProfile msg;
    robot::LegDrive drive;
    std::optional<granular_hopper::core::KickoffProfile> profile;
  };
  void OnKickoff(const granular_hopper::KickoffProfile::ConstPtr& msg);
  void OnLegCommand(const granular_hopper::LegCommand::ConstPtr& msg);
  void RunHop(const PendingHop& pending);
  /// Lockstep: spins until a command stamped in [tick, tick + control period) arrives, the timeout passes (warns,
  /// holds) or a stop. After 3 missed periods in a row it stops waiting for the rest of the hop.
  void AwaitCommand(const ros::Time& tick);
  /// Lockstep, at the start of a hop: waits (up to the timeout) for the controller's state subscription and
  /// command publisher.
  void AwaitController();
  void LogSummary(const robot::HopResult& r, robot::RobotPhase end, std::uint32_t index) const;

  ros::NodeHandle nh_;
  HopperSimOptions options_;
  SimClock clock_;
  robot::HopperParams params_;
  std::unique_ptr<robot::HopperDynamics> robot_;
  std::unique_ptr<BagWriter> bag_;
  std::unique_ptr<RobotTopics> topics_;
  std::unique_ptr<KickoffResults> results_;
  ros::Subscriber kickoff_sub_, leg_sub_;
  std::deque<PendingHop> queue_;
  double held_command_N_ = 0.0;
  ros::Time hop_start_, awaited_tick_;
  bool tick_answered_ = false, gave_up_ = false, warned_stamp_ = false;
  std::uint32_t trials_done_ = 0;
  std::uint32_t missed_ticks_ = 0, consecutive_misses_ = 0;
  bool failed_ = false;
  bool running_ = false;  // a hop is under way (commands accepted now wait behind it)
};

}  // namespace granular_hopper_ros
