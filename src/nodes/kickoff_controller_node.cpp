// Kick-off controller node: publishes one KickoffProfile from its parameters.
#include <ros/ros.h>

#include "granular_hopper/ros/kickoff_controller.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "kickoff_controller");
  // Held for the whole run: when the last NodeHandle dies roscpp shuts down, logging included.
  ros::NodeHandle nh, pnh("~");
  try {
    granular_hopper_ros::KickoffController controller(nh, granular_hopper_ros::ReadKickoffControllerOptions(pnh));
    return controller.Run();
  } catch (const std::exception& e) {
    ROS_ERROR("kickoff_controller: %s", e.what());
    return 1;
  }
}
