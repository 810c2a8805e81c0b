// The model a diagnosis fits: a plate scenario (plate trials) or a robot scenario (hops), both ROM. Fits, candidate
// terms and reports work on this one value; only re-simulation and the parameters that are not the terrain's differ.
#pragma once

#include <yaml-cpp/yaml.h>

#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/plate_scenario.h"
#include "granular_hopper/robot_scenario.h"

namespace granular_hopper::diagnosis {

class Model {
 public:
  Model() = default;
  Model(PlateScenario plate) : s_(std::move(plate)) {}  // NOLINT: a plate scenario is a model
  /// Parses the robot's URDF once (its links and loop closures are not fitted; the fits copy the model thousands of
  /// times); throws what MakeHopperParams throws.
  Model(RobotScenario robot);  // NOLINT: so is a robot's
  bool IsRobot() const { return std::holds_alternative<RobotScenario>(s_); }
  /// Throw InvalidArgument when the model is of the other kind.
  const PlateScenario& plate() const;
  PlateScenario& plate();
  const RobotScenario& robot() const;
  RobotScenario& robot();
  const RomTerrainConfig& terrain() const;
  RomTerrainConfig& terrain();
  const std::string& backend() const;
  /// "plate" or "robot", for messages.
  const char* kind() const { return IsRobot() ? "robot" : "plate"; }
  /// The config the simulator runs (hop.launch config:=..., with robot:=true for a robot).
  YAML::Node ToYaml() const;
  /// A robot's dynamics parameters with the URDF parsed at construction.
  granular_hopper::robot::HopperParams robot_params() const;

 private:
  std::variant<PlateScenario, RobotScenario> s_;
  std::shared_ptr<const granular_hopper::robot::HopperModel> urdf_;
};

/// A model read from a config file or a bag's config text: a robot scenario when it has a `robot` section.
Model LoadModel(const YAML::Node& root, const std::string& source, const std::string& base_dir);
Model LoadModelFile(const std::string& path);

/// The robot's own parameters a recalibration may move (besides the terrain's): one table that getting, setting,
/// ranges and the default fit iterate.
struct RobotParameterSpec {
  const char* name;  // robot.spring.stiffness, ...
  const char* unit;
  core::Interval range;
  double& (*slot)(RobotScenario&);
  bool default_fit;  // fitted unless the user names the parameters (the spring: what a rover's leg is least sure of)
  // Robot-side physics the diagnosis may add: its candidate term's name ("" for none), offered while the parameter
  // is zero (the config leaves the effect out), and the value its fit starts from.
  const char* term = "";
  double start = 0.0;
};
const std::vector<RobotParameterSpec>& RobotParameterTable();
const RobotParameterSpec* FindRobotParameter(const std::string& name);
/// The robot parameter whose candidate term this is, or null.
const RobotParameterSpec* FindRobotTerm(const std::string& term);

}  // namespace granular_hopper::diagnosis
