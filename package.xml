<?xml version="1.0"?>
<package format="3">
  <name>granular_hopper</name>
  <version>0.1.0</version>
  <description>
    Simulates a small planetary hopping rover kicking off from loose regolith: a force-driven plate or
    hopping robot on a reduced-order (spring-damper, inertial, plastic, frictional) or DEM terrain,
    with ROS nodes, rosbag recording and replay, and sim-vs-real diagnosis.
  </description>
  <maintainer email="dev@granular-hopper.example.org">granular_hopper developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>cmake</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <build_depend>eigen</build_depend>
  <build_depend>yaml-cpp</build_depend>

  <depend>roscpp</depend>
  <depend>rosbag</depend>
  <depend>roslib</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_msgs</depend>
  <depend>urdfdom</depend>
  <depend>libceres-dev</depend>
  <depend>libnlopt-cxx-dev</depend>

  <exec_depend>message_runtime</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>rosbash</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- dem_sweep's distributed engine (engine lammps, over MPI); its tests run a tiny bed on 1 and 2 ranks. -->
  <exec_depend>lammps</exec_depend>
  <exec_depend>openmpi-bin</exec_depend>
  <!-- Optional, not installed by default (a GUI stack): rviz for `hop.launch rviz:=true`, xvfb for headless
       screenshots; the setup script's rviz option installs both (scripts/setup, see its header). -->

  <test_depend>rostest</test_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>rospy</test_depend>
</package>
