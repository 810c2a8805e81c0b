// The simulator node in robot mode: the spring-driven hopper on the reduced-order terrain or with its foot on the
// DEM bed (the config's backend), serving kick-off
// commands on /kickoff, taking a rover controller's leg commands on /hopper/leg_command (free-running or in
// lockstep), publishing and recording. Chosen by terrain_sim_node when its config has a `robot` section.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <ros/ros.h>

#include <granular_hopper/KickoffProfile.h>
#include <granular_hopper/LegCommand.h>

#include "granular_hopper/robot_scenario.h"
#include "granular_hopper/ros/robot_topics.h"
#include "granular_hopper/ros/trial_server.h"

namespace granular_hopper_ros {

struct HopperSimOptions {
  granular_hopper::RobotScenario scenario;
  std::string scenario_source;  // for logs
  TrialServerOptions server;
  std::string replay_bag;  // non-empty: run the hops recorded there (kick-offs and leg commands), then exit
  // Lockstep: every control period the simulator publishes /hopper/state and waits (up to command_timeout of wall
  // time) for a LegCommand stamped with it. Free-running: commands apply at the next control period.
  bool lockstep = false;
  double control_period_s = 1.0e-3;
  double command_timeout_s = 1.0;
  double max_leg_force_N = 2000.0;
  std::string world_frame = "world";
  std::string tf_prefix;
  double particles_rate_hz = 50.0;  // on a bed of grains: sim-time rate of /terrain/particles; 0: never
};

/// True when the node's config (~config or ~config_file, else the model recorded in ~replay_bag) has a `robot`
/// section.
bool HasRobotConfig(const ros::NodeHandle& pnh);
/// A leg command as the bag recorded it: when it was applied.
struct RecordedLegCommand {
  std::int64_t applied_ns;
  granular_hopper::LegCommand msg;
};
/// The kick-offs of options.replay_bag; its leg commands go to *legs. Throws std::runtime_error naming the bag.
std::vector<QueuedCommand> LoadRobotReplay(const HopperSimOptions& options, std::vector<RecordedLegCommand>* legs);
/// Throws core::ConfigError naming the bad parameter or config key.
HopperSimOptions ReadHopperSimOptions(const ros::NodeHandle& pnh);

class HopperSim final : public TrialRunner {
 public:
  /// Loads the URDF (and on the DEM backend prepares or loads the bed), stands the robot at the default kick-off
  /// angle (a bad one throws; on a bed it settles there, logging its progress).
  HopperSim(ros::NodeHandle nh, HopperSimOptions options, SimClock& clock);
  /// A replay: these leg commands apply at the control tick of their recorded time, instead of a controller's.
  void ReplayLegCommands(std::vector<RecordedLegCommand> legs);

  void Advertise(ros::NodeHandle& nh, BagWriter* bag) override;
  std::string Check(const granular_hopper::KickoffProfile& msg) const override;
  TrialEnd Run(const granular_hopper::KickoffProfile& msg, std::uint32_t trial,
               const std::function<void()>& started) override;
  void PublishIdle(const ros::Time& stamp) override;
  std::string ConfigYaml() const override;

 private:
  void OnLegCommand(const granular_hopper::LegCommand::ConstPtr& msg);
  /// Replay, at a control tick: the recorded leg commands due by now.
  void ApplyRecordedLegCommands();
  /// Lockstep: spins until a command stamped in [tick, tick + control period) arrives, the timeout passes (warns,
  /// holds) or a stop. After 3 missed periods in a row it stops waiting for the rest of the hop.
  void AwaitCommand(const ros::Time& tick);
  /// Lockstep, at the start of a hop: waits (up to the timeout) for the controller's state subscription and
  /// command publisher.
  void AwaitController();
  void LogSummary(const robot::HopResult& r, robot::RobotPhase end, std::uint32_t index) const;

  ros::NodeHandle nh_;
  HopperSimOptions options_;
  SimClock& clock_;
  std::unique_ptr<robot::HopperDynamics> robot_;
  std::unique_ptr<RobotTopics> topics_;
  ros::Subscriber leg_sub_;
  std::optional<std::deque<RecordedLegCommand>> replay_legs_;
  double held_command_N_ = 0.0;
  ros::Time hop_start_, awaited_tick_;
  bool tick_answered_ = false, gave_up_ = false, warned_stamp_ = false;
  std::uint32_t missed_ticks_ = 0, consecutive_misses_ = 0;
  bool controller_gone_ = false;       // lockstep: its node died (its link lingers), until a command arrives
  std::uint32_t gone_publishers_ = 0;  // publishers counted when it was found dead: one more is a new controller
};

}  // namespace granular_hopper_ros
