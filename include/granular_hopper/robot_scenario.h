// The robot scenario of config/robot_rom.yaml: URDF, loop closures, spring, stops, foot contact, terrain.
//
// Loading is strict like the plate scenario's (unknown keys and out-of-range values throw ConfigError naming
// the key). The terrain section has the plate's schema: the foot is the paper's 150 x 50 mm plate, so the
// plate's ROM laws apply to it unchanged.
#pragma once

#include <yaml-cpp/yaml.h>

#include <memory>
#include <string>
#include <vector>

#include "granular_hopper/plate_scenario.h"
#include "granular_hopper/robot/hop.h"
#include "granular_hopper/robot/hopper_dynamics.h"
#include "granular_hopper/robot/robot_model.h"

namespace granular_hopper {

struct RobotScenario {
  std::string backend = "rom";  // rom: the terrain section's laws; dem: the foot on the dem section's bed
  std::vector<std::string> defaulted_sections;  // left out of the config (see PlateScenario)
  std::string urdf_path;  // as written in the config: absolute, or relative to the config file's directory
  std::string base_dir;   // directory relative paths are resolved against
  robot::LoopClosures closures;
  robot::LegSpring spring;
  robot::LegStops stops;
  robot::LegJoint joint;  // robot.joint: the linkage's losses (none unless the config says)
  robot::FootContactSpec foot;
  RomTerrainConfig terrain;  // the rom backend's (kept, and checked, for dem too)
  DemConfig dem;             // the dem backend's: its plate fields are the foot's (friction, start_back, settle)
  bool dt_given = false;     // simulation.dt written: on the dem backend it overrides the DEM step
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
/// The same with the URDF already parsed (for a scenario whose links and loop closures it was parsed with).
robot::HopperParams MakeHopperParams(const RobotScenario& scenario, const robot::HopperModel& model);
/// The bed the foot stands on: null for the rom backend; for dem, the dem section's bed (prepared, or read from the
/// cache: minutes for a new bed, progress reports it) with the foot's collision box from the model.
std::unique_ptr<robot::FootBed> MakeFootBed(const RobotScenario& scenario, const robot::HopperModel& model,
                                            const dem::DemProgress& progress = nullptr);
/// The dynamics on the scenario's backend.
std::unique_ptr<robot::HopperDynamics> MakeHopper(const RobotScenario& scenario,
                                                  const dem::DemProgress& progress = nullptr);

}  // namespace granular_hopper
