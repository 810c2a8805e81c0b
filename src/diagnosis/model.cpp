#include "granular_hopper/diagnosis/model.h"

#include "granular_hopper/core/yaml_reader.h"

namespace granular_hopper::diagnosis {

using core::InvalidArgument;

namespace {

// The scenario of kind T in s (const or not), or an error naming both kinds.
template <typename T, typename Variant>
auto& Get(Variant& s, const char* want) {
  if (auto* p = std::get_if<T>(&s)) return *p;
  throw InvalidArgument(std::string("the diagnosis model is a ") +
                        (std::holds_alternative<RobotScenario>(s) ? "robot" : "plate") + " scenario; expected a " +
                        want + " scenario (a robot config has a robot section)");
}

}  // namespace

Model::Model(RobotScenario robot) : s_(std::move(robot)) {
  urdf_ = std::make_shared<granular_hopper::robot::HopperModel>(MakeHopperParams(std::get<RobotScenario>(s_)).model);
}

const PlateScenario& Model::plate() const { return Get<PlateScenario>(s_, "plate"); }
PlateScenario& Model::plate() { return Get<PlateScenario>(s_, "plate"); }
const RobotScenario& Model::robot() const { return Get<RobotScenario>(s_, "robot"); }
RobotScenario& Model::robot() { return Get<RobotScenario>(s_, "robot"); }

const RomTerrainConfig& Model::terrain() const { return IsRobot() ? robot().terrain : plate().terrain; }
RomTerrainConfig& Model::terrain() { return IsRobot() ? robot().terrain : plate().terrain; }
const std::string& Model::backend() const { return IsRobot() ? robot().backend : plate().backend; }

YAML::Node Model::ToYaml() const {
  return IsRobot() ? granular_hopper::ToYaml(robot()) : granular_hopper::ToYaml(plate());
}

granular_hopper::robot::HopperParams Model::robot_params() const { return MakeHopperParams(robot(), *urdf_); }

Model LoadModel(const YAML::Node& root, const std::string& source, const std::string& base_dir) {
  if (root.IsMap() && root["robot"]) return LoadRobotScenario(root, source, base_dir);
  return LoadPlateScenario(root, source);
}

Model LoadModelFile(const std::string& path) {
  const YAML::Node root = core::LoadYamlFile(path);
  if (root.IsMap() && root["robot"]) return LoadRobotScenarioFile(path);
  return LoadPlateScenarioFile(path);
}

const std::vector<RobotParameterSpec>& RobotParameterTable() {
  using core::Interval;
  // Ranges a real leg can have: they bound a fit, which must not wander into a spring no rover carries.
  static const std::vector<RobotParameterSpec> table{
      {"robot.spring.stiffness", "N m/rad", Interval{0.1, 1e4, true, false},
       [](RobotScenario& s) -> double& { return s.spring.stiffness_Nm_per_rad; }, true},
      {"robot.spring.stored_energy", "J", Interval{0.01, 1e3, true, false},
       [](RobotScenario& s) -> double& { return s.spring.stored_energy_J; }, true},
      // A spring that returns less than it stores (see LegSpring): on a release alone the same as a weaker spring.
      {"robot.spring.hysteresis", "-", Interval{0.0, 0.95, true, false},
       [](RobotScenario& s) -> double& { return s.spring.hysteresis; }, false, "spring_hysteresis", 0.1},
      {"robot.stops.stiffness", "N m/rad", Interval{1.0, 1e6, true, false},
       [](RobotScenario& s) -> double& { return s.stops.stiffness_Nm_per_rad; }, false},
      {"robot.stops.damping", "N m s/rad", Interval{1e-4, 1e3, true, false},
       [](RobotScenario& s) -> double& { return s.stops.damping_Nms_per_rad; }, false},
      // Losses in the linkage: viscous (a rate-dependent torque) and Coulomb (a constant one against the stroke).
      {"robot.joint.damping", "N m s/rad", Interval{0.0, 1e3, true, false},
       [](RobotScenario& s) -> double& { return s.joint.damping_Nms_per_rad; }, false, "linkage_damping", 0.01},
      {"robot.joint.friction", "N m", Interval{0.0, 1e3, true, false},
       [](RobotScenario& s) -> double& { return s.joint.friction_Nm; }, false, "linkage_friction", 0.05},
      {"robot.foot.tangential_stiffness", "N/m", Interval{1e2, 1e8, true, false},
       [](RobotScenario& s) -> double& { return s.foot.tangential_stiffness_N_per_m; }, false},
      {"robot.foot.tangential_damping", "N s/m", Interval{1e-2, 1e5, true, false},
       [](RobotScenario& s) -> double& { return s.foot.tangential_damping_Ns_per_m; }, false},
      // A compliant sole: an elastic pad in series with the bed, which gives back what it stores while the bed keeps
      // its crater. At 1e-4 m/N a 300 N stance would flatten it by 3 cm: no sole is softer.
      {"robot.foot.pad_compliance", "m/N", Interval{0.0, 1e-4, true, false},
       [](RobotScenario& s) -> double& { return s.foot.pad_compliance_m_per_N; }, false, "compliant_foot", 1e-5},
  };
  return table;
}

const RobotParameterSpec* FindRobotParameter(const std::string& name) {
  for (const RobotParameterSpec& p : RobotParameterTable()) {
    if (name == p.name) return &p;
  }
  return nullptr;
}

const RobotParameterSpec* FindRobotTerm(const std::string& term) {
  for (const RobotParameterSpec& p : RobotParameterTable()) {
    if (*p.term != '\0' && term == p.term) return &p;
  }
  return nullptr;
}

}  // namespace granular_hopper::diagnosis
