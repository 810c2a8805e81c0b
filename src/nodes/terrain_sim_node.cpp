// Simulator node: DEM or ROM terrain under a force-driven plate. All logic lives in TerrainSim.
#include <csignal>

#include <ros/ros.h>

#include "granular_hopper/ros/terrain_sim.h"

int main(int argc, char** argv) {
  // Own signal handling, so Ctrl-C finishes the current message and closes the bag properly.
  ros::init(argc, argv, "terrain_sim", ros::init_options::NoSigintHandler);
  std::signal(SIGINT, [](int) { granular_hopper_ros::TerrainSim::RequestStop(); });
  std::signal(SIGTERM, [](int) { granular_hopper_ros::TerrainSim::RequestStop(); });
  // Held for the whole run: when the last NodeHandle dies roscpp shuts down, logging included.
  ros::NodeHandle nh, pnh("~");
  try {
    granular_hopper_ros::TerrainSim sim(nh, granular_hopper_ros::ReadTerrainSimOptions(pnh));
    return sim.Run();
  } catch (const std::exception& e) {
    ROS_ERROR("terrain_sim: %s", e.what());
    return 1;
  }
}
