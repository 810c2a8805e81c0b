// Simulator node: DEM or ROM terrain under a force-driven plate (TerrainSim), or the hopping robot on the ROM
// terrain (HopperSim). All logic lives in those classes.
#include <csignal>

#include <ros/ros.h>

#include "granular_hopper/ros/hopper_sim.h"
#include "granular_hopper/ros/launch_end.h"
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
    int code = 0;
    bool end_launch = false;
    if (granular_hopper_ros::HasRobotConfig(pnh)) {
      auto options = granular_hopper_ros::ReadHopperSimOptions(pnh);
      end_launch = options.end_launch;
      code = granular_hopper_ros::HopperSim(nh, std::move(options)).Run();
    } else {
      auto options = granular_hopper_ros::ReadTerrainSimOptions(pnh);
      end_launch = options.end_launch;
      code = granular_hopper_ros::TerrainSim(nh, std::move(options)).Run();
    }
    // A normal end closes the launch as Ctrl-C would; a failure keeps roslaunch's alarm.
    if (code == 0 && end_launch && !granular_hopper_ros::StopRequested()) {
      granular_hopper_ros::EndParentLaunch(&granular_hopper_ros::StopRequested);
    }
    return code;
  } catch (const std::exception& e) {
    ROS_ERROR("terrain_sim: %s", e.what());
    return 1;
  }
}
