// The robot scenario of config/robot_rom.yaml: URDF, loop closures, spring, stops, foot contact, terrain.
//
// Loading is strict like the plate scenario's (unknown keys and out-of-range values throw ConfigError naming
// the key). The terrain section has the plate's schema: the foot is the paper's 150 x 50 mm plate, so the
// plate's ROM laws apply to it unchanged.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>

#include "granular_hopper/plate_scenario.h"
#include "granular_hopper/robot/hop.h"
#include "granular_hopper/robot/hopper_dynamics.h"
#include "granular_hopper/robot/robot_model.h"

namespace granular_hopper {

struct RobotScenario {
  std::string urdf_path;  // as written in the config: absolute, or relative to the config file's directory
  std::string base_dir;   // directory relative paths are resolved against
  robot::LoopClosures closures;
  robot::LegSpring spring;
  robot::LegStops stops;
  robot::FootContactSpec foot;
  RomTerrainConfig terrain;
  double kick_angle_rad = 1.0471975511965976;  // 60 deg, the default command
  std::string drive = "spring";                // spring | profile
  robot::HopOptions hop;
  double dt_s = 2.0e-5;
  double gravity_mps2 = 9.81;
  double publish_rate_hz = 1000.0;
  std::string ResolvedUrdfPath() const;
};

RobotScenario LoadRobotScenario(const YAML::Node& root, const std::string& source, const std::string& base_dir);
RobotScenario LoadRobotScenarioFile(const std::string& path);
YAML::Node ToYaml(const RobotScenario& scenario);
/// Parses the URDF and builds the dynamics parameters; errors name the config key or the URDF element.
robot::HopperParams MakeHopperParams(const RobotScenario& scenario);

}  // namespace granular_hopper
