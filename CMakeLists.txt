cmake_minimum_required(VERSION 3.16)
project(granular_hopper CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-Wall -Wextra)

# catkin and roslaunch need Debian's python; a pyenv python3 first on PATH would break them.
if(NOT PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python used by catkin")
endif()
# catkin caches the environment at configure time and only lists directories that exist then; without this a
# first plain configure leaves the generated python messages off PYTHONPATH for run_tests.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/devel/lib/python3/dist-packages)

set(ROS_DEPS roscpp rosbag roslib std_msgs geometry_msgs sensor_msgs visualization_msgs rosgraph_msgs tf2 tf2_ros tf2_msgs)
find_package(catkin REQUIRED COMPONENTS ${ROS_DEPS} message_generation)
find_package(Eigen3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(OpenMP REQUIRED)
find_package(urdfdom REQUIRED)
find_package(Ceres REQUIRED)
find_package(NLopt REQUIRED PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx NO_DEFAULT_PATH)

add_message_files(FILES KickoffProfile.msg KickoffResult.msg FaceForce.msg PlateContact.msg HopMetrics.msg HopperState.msg
  LegCommand.msg)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES granular_hopper_core granular_hopper_ros
  CATKIN_DEPENDS ${ROS_DEPS} message_runtime
  DEPENDS EIGEN3)

# ---- ROS-free core: Eigen, yaml-cpp and the standard library only ----
# Enforced: configuring fails if a core file includes anything from ROS.
file(GLOB_RECURSE GH_CORE_FILES src/core/* src/rom/* src/dem/* src/robot/* src/diagnosis/* src/plate_scenario.cpp src/robot_scenario.cpp
  include/granular_hopper/core/* include/granular_hopper/rom/* include/granular_hopper/dem/* include/granular_hopper/robot/* include/granular_hopper/diagnosis/*
  include/granular_hopper/plate_scenario.h include/granular_hopper/robot_scenario.h)
foreach(f ${GH_CORE_FILES})
  file(STRINGS ${f} GH_ROS_INCLUDES REGEX "#include [<\"](ros/|rosbag/|tf2|xmlrpcpp/|[a-z_]+_msgs/|granular_hopper/[A-Z])")
  if(GH_ROS_INCLUDES)
    message(FATAL_ERROR "${f} is part of the ROS-free core but includes ${GH_ROS_INCLUDES}")
  endif()
endforeach()
add_library(granular_hopper_core
  src/core/checkpoint_file.cpp
  src/core/errors.cpp
  src/core/kickoff_profile.cpp
  src/core/yaml_reader.cpp
  src/core/plate_state.cpp
  src/core/hop_metrics.cpp
  src/core/plate_trial.cpp
  src/core/stop.cpp
  src/core/process.cpp
  src/rom/extra_term.cpp
  src/rom/terrain_law.cpp
  src/rom/terrain_config.cpp
  src/rom/rom_plate.cpp
  src/dem/contact_laws.cpp
  src/dem/dem_world.cpp
  src/dem/large_array.cpp
  src/dem/dem_world_io.cpp
  src/dem/bed.cpp
  src/dem/probes.cpp
  src/dem/dem_plate.cpp
  src/dem/dem_foot.cpp
  src/dem/sweep.cpp
  src/dem/lammps_engine.cpp
  src/robot/leg_linkage.cpp
  src/robot/robot_model.cpp
  src/robot/hopper_dynamics.cpp
  src/robot/hop.cpp
  src/robot/hopper_frames.cpp
  src/diagnosis/recording.cpp
  src/diagnosis/lammps_csv.cpp
  src/diagnosis/model.cpp
  src/diagnosis/dataset.cpp
  src/diagnosis/compare.cpp
  src/diagnosis/residual_test.cpp
  src/diagnosis/discovery.cpp
  src/diagnosis/measurement.cpp
  src/diagnosis/recalibrate.cpp
  src/diagnosis/candidates.cpp
  src/diagnosis/diagnose.cpp
  src/diagnosis/concealed.cpp
  src/diagnosis/realism.cpp
  src/diagnosis/report.cpp
  src/plate_scenario.cpp
  src/robot_scenario.cpp)
target_include_directories(granular_hopper_core PUBLIC include ${EIGEN3_INCLUDE_DIR})
target_link_libraries(granular_hopper_core PUBLIC yaml-cpp OpenMP::OpenMP_CXX urdfdom::urdfdom_model Ceres::ceres NLopt::nlopt_cxx)
# sqrt never sets errno here, which lets loops that take square roots vectorize (the DEM contact kernel).
# No semantic interposition: the library's own calls to its exported functions may be inlined (the DEM step's
# per-grain helpers).
target_compile_options(granular_hopper_core PRIVATE -fno-math-errno -fno-semantic-interposition)
# The DEM contact kernel picks AVX-512 / AVX2 at load time anyway; this builds everything else for this CPU too.
option(GH_NATIVE "Compile the core for this machine's CPU (-march=native)" OFF)
if(GH_NATIVE)
  target_compile_options(granular_hopper_core PRIVATE -march=native)
endif()

# ---- ROS adapters: message conversion, bag I/O, the node classes ----
add_library(granular_hopper_ros
  src/ros/conversions.cpp
  src/ros/bag_writer.cpp
  src/ros/xmlrpc_yaml.cpp
  src/ros/params.cpp
  src/ros/plate_topics.cpp
  src/ros/trial_bag.cpp
  src/ros/recording_bag.cpp
  src/ros/sim_clock.cpp
  src/ros/trial_server.cpp
  src/ros/terrain_sim.cpp
  src/ros/robot_conversions.cpp
  src/ros/robot_topics.cpp
  src/ros/hopper_sim.cpp
  src/ros/kickoff_controller.cpp
  src/ros/kickoff_results.cpp)
target_include_directories(granular_hopper_ros PUBLIC include ${catkin_INCLUDE_DIRS})
target_link_libraries(granular_hopper_ros PUBLIC granular_hopper_core ${catkin_LIBRARIES})
add_dependencies(granular_hopper_ros ${PROJECT_NAME}_generate_messages_cpp)

set(GH_NODES terrain_sim_node kickoff_controller_node)
set(GH_TOOLS dem_sweep dem_bench hop_diagnose hop_conceal lammps_to_bag)
set(GH_CORE_TOOLS robot_table3 robot_bench diagnosis_bench)  # ROS-free: link the core only
set(GH_EXECUTABLES ${GH_NODES} ${GH_TOOLS} ${GH_CORE_TOOLS})
foreach(node ${GH_NODES})
  add_executable(${node} src/nodes/${node}.cpp)
  target_link_libraries(${node} granular_hopper_ros)
endforeach()
foreach(tool ${GH_TOOLS})
  add_executable(${tool} src/tools/${tool}.cpp)
  target_link_libraries(${tool} granular_hopper_ros)
endforeach()
foreach(tool ${GH_CORE_TOOLS})
  add_executable(${tool} src/tools/${tool}.cpp)
  target_link_libraries(${tool} granular_hopper_core)
endforeach()

# rosrun ignores everything under <package>/build/, which is where a plain `cmake -S . -B build` puts the
# executables. Links in a hidden directory make `rosrun granular_hopper <exe>` work; roslaunch skips hidden
# directories, so it still finds exactly one executable.
string(FIND "${CATKIN_DEVEL_PREFIX}/" "${PROJECT_SOURCE_DIR}/build/" GH_DEVEL_IN_SOURCE_BUILD)
if(GH_DEVEL_IN_SOURCE_BUILD EQUAL 0)
  foreach(node ${GH_EXECUTABLES})
    add_custom_command(TARGET ${node} POST_BUILD
      COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_SOURCE_DIR}/.rosrun
      COMMAND ${CMAKE_COMMAND} -E create_symlink $<TARGET_FILE:${node}> ${PROJECT_SOURCE_DIR}/.rosrun/${node})
  endforeach()
endif()

install(TARGETS granular_hopper_core granular_hopper_ros ${GH_EXECUTABLES}
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/ DESTINATION ${CATKIN_GLOBAL_INCLUDE_DESTINATION})
install(DIRECTORY launch config urdf DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
catkin_install_python(PROGRAMS examples/minimal_rover_controller.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# ---- Tests: gtest for the core (no master), rostest for the node graph ----
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  catkin_add_gtest(test_core
    test/core/test_errors.cpp
    test/core/test_kickoff_profile.cpp
    test/core/test_yaml_reader.cpp
    test/core/test_terrain_law.cpp
    test/core/test_rom_laws.cpp
    test/core/test_rom_plate.cpp
    test/core/test_plate_scenario.cpp
    test/core/test_plate_trial.cpp
    test/core/test_dem_contact.cpp
    test/core/test_dem_bed.cpp
    test/core/test_dem_sweep.cpp
    test/core/test_lammps_engine.cpp
    test/core/test_robot.cpp
    test/core/test_robot_dem.cpp
    test/core/test_config_fuzz.cpp
    test/core/test_recording.cpp
    test/core/test_lammps_csv.cpp
    test/core/test_compare.cpp
    test/core/test_recalibrate.cpp
    test/core/test_candidates.cpp
    test/core/test_diagnose.cpp
    test/core/test_hop_diagnose.cpp
    test/core/test_open_world.cpp
    test/core/test_realism.cpp)
  target_link_libraries(test_core granular_hopper_core gtest_main)
  target_compile_definitions(test_core PRIVATE GRANULAR_HOPPER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

  catkin_add_gtest(test_ros_adapters test/ros/test_conversions.cpp test/ros/test_robot_conversions.cpp
    test/ros/test_bag_writer.cpp test/ros/test_recording_bag.cpp test/ros/test_message_fuzz.cpp)
  target_link_libraries(test_ros_adapters granular_hopper_ros gtest_main)
  target_compile_definitions(test_ros_adapters PRIVATE GRANULAR_HOPPER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

  file(GLOB ROSTESTS RELATIVE ${PROJECT_SOURCE_DIR} test/rostest/*.test)
  foreach(t ${ROSTESTS})
    add_rostest(${t} DEPENDENCIES terrain_sim_node kickoff_controller_node hop_diagnose hop_conceal
                ${PROJECT_NAME}_generate_messages_py)
  endforeach()
endif()
