// The simulator node's plate trials: the configured terrain backend (DEM or ROM) under a force-driven plate, run by
// the TrialServer (sim time, queue, bag, answers), publishing the plate's topics and the grain field.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <ros/ros.h>

#include <granular_hopper/KickoffProfile.h>

#include "granular_hopper/core/plate_backend.h"
#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/plate_scenario.h"
#include "granular_hopper/ros/plate_topics.h"
#include "granular_hopper/ros/trial_server.h"

namespace granular_hopper_ros {

namespace core = granular_hopper::core;

struct TerrainSimOptions {
  granular_hopper::PlateScenario scenario;
  std::string scenario_source;  // where the scenario came from, for logs
  TrialServerOptions server;
  std::string replay_bag;  // non-empty: run the commands recorded there, then exit
  std::string replay_topic = "/kickoff";
  double particles_rate_hz = 50.0;  // sim-time rate of /terrain/particles for backends with grains; 0: never
  FrameIds frames;
};

/// Reads ~config (a scenario, normally rosparam-loaded from config/*.yaml) and the node's other parameters.
/// Throws granular_hopper::core::InvalidArgument (ConfigError) naming the bad parameter.
TerrainSimOptions ReadTerrainSimOptions(const ros::NodeHandle& pnh);
/// The commands of options.replay_bag, and its recorded model when the options give none (a robot hop's bag is
/// refused). Throws std::runtime_error or core::ConfigError naming the bag.
std::vector<QueuedCommand> LoadPlateReplay(TerrainSimOptions& options);

class TerrainSim final : public TrialRunner {
 public:
  /// Prepares the backend (a DEM bed may take minutes the first time) and advertises the plate's topics.
  TerrainSim(ros::NodeHandle nh, TerrainSimOptions options, SimClock& clock);

  void Advertise(ros::NodeHandle& nh, BagWriter* bag) override;
  std::string Check(const granular_hopper::KickoffProfile& msg) const override;
  TrialEnd Run(const granular_hopper::KickoffProfile& msg, std::uint32_t trial,
               const std::function<void()>& started) override;
  void PublishIdle(const ros::Time& stamp) override;
  std::string ConfigYaml() const override;

 private:
  void LogSummary(const core::PlateTrial& trial, std::uint32_t index) const;

  ros::NodeHandle nh_;
  TerrainSimOptions options_;
  SimClock& clock_;
  std::unique_ptr<PlateTopics> topics_;
  std::unique_ptr<core::PlateBackend> backend_;
};

}  // namespace granular_hopper_ros
