// Simulator node: the TrialServer (sim time, queue, bag, answers) running plate trials on the DEM or ROM terrain
// (TerrainSim), or the hopping robot's hops (HopperSim). All logic lives in those classes.
#include <csignal>

#include <ros/ros.h>

#include "granular_hopper/core/stop.h"
#include "granular_hopper/ros/hopper_sim.h"
#include "granular_hopper/ros/launch_end.h"
#include "granular_hopper/ros/terrain_sim.h"

namespace {

// The simulator a config asks for, served until its end; the process exit status.
int Simulate(ros::NodeHandle& nh, const ros::NodeHandle& pnh, bool* end_launch) {
  using namespace granular_hopper_ros;
  // A config with a robot section runs the hopping robot; otherwise the plate on the DEM or ROM terrain.
  if (HasRobotConfig(pnh)) {
    HopperSimOptions options = ReadHopperSimOptions(pnh);
    *end_launch = options.server.end_launch;
    std::vector<QueuedCommand> replay;
    std::vector<RecordedLegCommand> legs;
    if (!options.replay_bag.empty()) replay = LoadRobotReplay(options, &legs);
    TrialServer server(nh, options.server);
    const std::string replay_source = options.replay_bag;
    HopperSim sim(nh, std::move(options), server.clock());
    if (!replay_source.empty()) {
      server.Replay(std::move(replay), replay_source);
      sim.ReplayLegCommands(std::move(legs));
    }
    return server.Serve(sim);
  }
  TerrainSimOptions options = ReadTerrainSimOptions(pnh);
  *end_launch = options.server.end_launch;
  std::vector<QueuedCommand> replay;
  if (!options.replay_bag.empty()) replay = LoadPlateReplay(options);
  TrialServer server(nh, options.server);
  const std::string replay_source = options.replay_bag;
  TerrainSim sim(nh, std::move(options), server.clock());
  if (!replay_source.empty()) server.Replay(std::move(replay), replay_source);
  return server.Serve(sim);
}

}  // namespace

int main(int argc, char** argv) {
  // Own signal handling, so Ctrl-C finishes the current message and closes the bag properly.
  ros::init(argc, argv, "terrain_sim", ros::init_options::NoSigintHandler);
  std::signal(SIGINT, [](int) { granular_hopper::core::RequestStop(); });
  std::signal(SIGTERM, [](int) { granular_hopper::core::RequestStop(); });
  // Held for the whole run: when the last NodeHandle dies roscpp shuts down, logging included.
  ros::NodeHandle nh, pnh("~");
  try {
    bool end_launch = false;
    const int code = Simulate(nh, pnh, &end_launch);
    // A normal end closes the launch as Ctrl-C would; a failure keeps roslaunch's alarm.
    if (code == 0 && end_launch && !granular_hopper::core::StopRequested()) {
      granular_hopper_ros::EndParentLaunch(&granular_hopper::core::StopRequested);
    }
    return code;
  } catch (const granular_hopper::core::Interrupted& e) {
    // Ctrl-C while the bed was being prepared: a stop, not a failure; no half-made bed is cached.
    ROS_WARN("terrain_sim: %s", e.what());
    return 0;
  } catch (const std::exception& e) {
    ROS_ERROR("terrain_sim: %s", e.what());
    return 1;
  }
}
