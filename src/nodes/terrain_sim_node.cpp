// Simulator node: DEM or ROM terrain under a force-driven plate (TerrainSim), or the hopping robot on the ROM
// terrain (HopperSim). All logic lives in those classes.
#include <csignal>

#include <ros/ros.h>

#include "granular_hopper/ros/hopper_sim.h"
#include "granular_hopper/ros/terrain_sim.h"

int main(int argc, char** argv) {
  // Own signal handling, so Ctrl-C finishes the current message and closes the bag properly.
  ros::init(argc, argv, "terrain_sim", ros::init_options::NoSigintHandler);
  std::signal(SIGINT, [](int) { granular_hopper_ros::RequestStop(); });
  std::signal(SIGTERM, [](int) { granular_hopper_ros::RequestStop(); });
  // Held for the whole run: when the last NodeHandle dies roscpp shuts down, logging included.
  ros::NodeHandle nh, pnh("~");
  try {
    // A config with a robot section runs the hopping robot; otherwise the plate on the DEM or ROM terrain.
    if (granular_hopper_ros::HasRobotConfig(pnh)) {
      granular_hopper_ros::HopperSim sim(nh, granular_hopper_ros::ReadHopperSimOptions(pnh));
      return sim.Run();
    }
    granular_hopper_ros::TerrainSim sim(nh, granular_hopper_ros::ReadTerrainSimOptions(pnh));
    return sim.Run();
  } catch (const std::exception& e) {
    ROS_ERROR("terrain_sim: %s", e.what());
    return 1;
  }
}
