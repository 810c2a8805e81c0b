#include "granular_hopper/robot_scenario.h"

#include <cmath>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/core/yaml_reader.h"
#include "granular_hopper/dem/dem_foot.h"

namespace granular_hopper {

using core::ConfigError;
using core::DegToRad;
using core::Interval;
using core::RadToDeg;
using core::UnderKey;
using core::YamlReader;

namespace {

robot::Vec2 ReadPoint(YamlReader& r, const std::string& key, const robot::Vec2& fallback) {
  if (!r.Has(key)) {
    r.Child(key);  // marks it known
    return fallback;
  }
  const std::vector<double> v = r.NumberList(key, Interval::Any(), "m");
  if (v.size() != 2) {
    throw ConfigError("config '" + r.KeyPath(key) + "' has " + std::to_string(v.size()) +
                      " numbers; expected 2: [x, z] in the link frame");
  }
  return robot::Vec2(v[0], v[1]);
}

YAML::Node Point(const robot::Vec2& p) {
  YAML::Node n(YAML::NodeType::Sequence);
  n.push_back(core::YamlNumber(p.x()));
  n.push_back(core::YamlNumber(p.y()));
  n.SetStyle(YAML::EmitterStyle::Flow);
  return n;
}

}  // namespace

std::string RobotScenario::ResolvedUrdfPath() const {
  if (urdf_path.empty() || urdf_path[0] == '/' || base_dir.empty()) return urdf_path;
  return base_dir + "/" + urdf_path;
}

RobotScenario LoadRobotScenario(const YAML::Node& root, const std::string& source, const std::string& base_dir) {
  try {
    RobotScenario sc;
    sc.base_dir = base_dir;
    YamlReader r(root, "");
    const Interval any = Interval::Any();
    sc.backend = r.String("backend", sc.backend, {"rom", "dem"});
    sc.defaulted_sections = MissingSections(root, {sc.backend == "dem" ? "dem" : "terrain", "simulation"});
    for (const std::string& s : MissingSections(root["robot"], {"leg", "spring", "stops"})) {
      sc.defaulted_sections.push_back("robot." + s);
    }
    {
      YamlReader rb = r.Child("robot");
      sc.urdf_path = rb.String("urdf", "../urdf/hopper.urdf", {});
      {
        YamlReader l = rb.Child("leg");
        robot::LoopClosures& c = sc.closures;
        c.p_upper_rocker_tip = ReadPoint(l, "upper_rocker_tip", c.p_upper_rocker_tip);
        c.p_knee_upper_attach = ReadPoint(l, "knee_upper_attach", c.p_knee_upper_attach);
        c.p_lower_rocker_tip = ReadPoint(l, "lower_rocker_tip", c.p_lower_rocker_tip);
        c.p_foot_lower_attach = ReadPoint(l, "foot_lower_attach", c.p_foot_lower_attach);
        c.knee_ratio = l.Number("knee_ratio", c.knee_ratio, Interval::Closed(-10.0, 10.0), "");  // a gear
        l.RejectUnknownKeys();
      }
      {
        YamlReader s = rb.Child("spring");
        sc.spring.stiffness_Nm_per_rad = s.Number("stiffness", sc.spring.stiffness_Nm_per_rad, any, "N m/rad");
        // Angles are checked in the unit the key is written in.
        sc.spring.rest_angle_rad = DegToRad(
            s.Number("rest_angle_deg", RadToDeg(sc.spring.rest_angle_rad), Interval::Closed(-180.0, 180.0), "deg"));
        sc.spring.stored_energy_J = s.Number("stored_energy", sc.spring.stored_energy_J, any, "J");
        sc.spring.hysteresis = s.Number("hysteresis", sc.spring.hysteresis, any, "");
        s.RejectUnknownKeys();
        UnderKey("robot.spring", [&] { sc.spring.Validate(); });
      }
      {
        YamlReader s = rb.Child("stops");
        robot::LegStops& st = sc.stops;
        const double extension_deg =
            s.Number("extension_deg", RadToDeg(st.extension_angle_rad), Interval::Closed(0.0, 180.0), "deg");
        st.extension_angle_rad = DegToRad(extension_deg);
        st.compression_angle_rad = DegToRad(s.Number("compression_deg", RadToDeg(st.compression_angle_rad),
                                                     {extension_deg, 180.0, true, false}, "deg"));
        st.stiffness_Nm_per_rad = s.Number("stiffness", st.stiffness_Nm_per_rad, any, "N m/rad");
        st.damping_Nms_per_rad = s.Number("damping", st.damping_Nms_per_rad, any, "N m s/rad");
        s.RejectUnknownKeys();
        UnderKey("robot.stops", [&] { st.Validate(); });
      }
      {
        YamlReader s = rb.Child("joint");
        sc.joint.damping_Nms_per_rad = s.Number("damping", sc.joint.damping_Nms_per_rad, any, "N m s/rad");
        sc.joint.friction_Nm = s.Number("friction", sc.joint.friction_Nm, any, "N m");
        s.RejectUnknownKeys();
        UnderKey("robot.joint", [&] { sc.joint.Validate(); });
      }
      {
        YamlReader s = rb.Child("foot");
        sc.foot.segments = static_cast<int>(s.Integer("segments", sc.foot.segments, 1, 1000));
        sc.foot.tangential_stiffness_N_per_m =
            s.Number("tangential_stiffness", sc.foot.tangential_stiffness_N_per_m, any, "N/m");
        sc.foot.tangential_damping_Ns_per_m =
            s.Number("tangential_damping", sc.foot.tangential_damping_Ns_per_m, any, "N s/m");
        sc.foot.pad_compliance_m_per_N = s.Number("pad_compliance", sc.foot.pad_compliance_m_per_N, any, "m/N");
        s.RejectUnknownKeys();
        UnderKey("robot.foot", [&] { sc.foot.Validate(); });
      }
      sc.kick_angle_rad =
          DegToRad(rb.Number("kick_angle_deg", RadToDeg(sc.kick_angle_rad), Interval::OpenClosed(0.0, 90.0), "deg"));
      sc.drive = rb.String("drive", sc.drive, {"spring", "profile"});
      rb.RejectUnknownKeys();
    }
    sc.terrain = ReadRomTerrainConfig(r.Child("terrain"));
    sc.dem = ReadDemConfig(r.Child("dem"));
    {
      YamlReader s = r.Child("simulation");
      sc.dt_given = s.Has("dt");
      // A physics step above 1 ms cannot resolve the foot's contact (the critical step is checked with the model).
      sc.dt_s = s.Number("dt", sc.dt_s, Interval::OpenClosed(0.0, 1e-3), "s");
      sc.gravity_mps2 = s.Number("gravity", sc.gravity_mps2, Interval::Closed(0.0, 1000.0), "m/s^2");
      sc.publish_rate_hz = s.Number("publish_rate", sc.publish_rate_hz, Interval::OpenClosed(0.0, 1e6), "Hz");
      sc.hop.max_stance_s = s.Number("max_stance_time", sc.hop.max_stance_s, Interval::OpenClosed(0.0, 60.0), "s");
      sc.hop.flight_settle_s = s.Number("flight_settle_time", sc.hop.flight_settle_s, Interval::Closed(0.0, 1.0), "s");
      sc.hop.max_steps = s.Integer("max_steps", sc.hop.max_steps, 1, 1000000000000LL);
      if (sc.backend == "rom" || sc.dt_given) {
        try {
          sc.hop.MaxIntegratedSteps(sc.dt_s);
        } catch (const core::InvalidArgument& e) {
          throw ConfigError("config '" + s.KeyPath("max_steps") + "': " + e.what());
        }
      }
      s.RejectUnknownKeys();
    }
    r.RejectUnknownKeys();
    UnderKey("terrain", [&] { MakeRomTerrainLaws(sc.terrain); });
    if (sc.backend == "dem") {
      UnderKey("dem", [&] { MakeDemBedConfig(sc.dem, sc.gravity_mps2, sc.dt_given ? sc.dt_s : 0.0).Validate(); });
    }
    for (const rom::RomLawSpec& law : rom::RomLawTable()) {
      if (!law.robot && rom::IsEnabled(law, sc.terrain)) {
        throw ConfigError("config 'terrain." + std::string(law.key) +
                          ".enabled' = true: the robot's foot contact has no " + law.key +
                          " law (it is a plate-intrusion law); expected false");
      }
    }
    for (std::size_t i = 0; i < sc.terrain.extra_terms.size(); ++i) {
      const rom::ExtraTerm& t = sc.terrain.extra_terms[i];
      if (t.inertial() && t.direction() == rom::TermDirection::kTangential) {
        throw ConfigError("config 'terrain.extra_terms[" + std::to_string(i) + "]' ('" + t.name() +
                          "') is tangential with the feature accel_in: the robot's foot takes inertial terms only "
                          "in the normal direction (a horizontal force from the vertical acceleration would make its "
                          "mass matrix unsymmetric); expected direction normal, or a term without accel_in");
      }
    }
    return sc;
  } catch (const ConfigError& e) {
    throw ConfigError(source + ": " + e.what());
  }
}

RobotScenario LoadRobotScenarioFile(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash);
  return LoadRobotScenario(core::LoadYamlFile(path), "'" + path + "'", dir);
}

YAML::Node ToYaml(const RobotScenario& sc) {
  YAML::Node root;
  root["backend"] = sc.backend;
  YAML::Node rb = root["robot"];
  rb["urdf"] = sc.ResolvedUrdfPath();
  rb["leg"]["upper_rocker_tip"] = Point(sc.closures.p_upper_rocker_tip);
  rb["leg"]["knee_upper_attach"] = Point(sc.closures.p_knee_upper_attach);
  rb["leg"]["lower_rocker_tip"] = Point(sc.closures.p_lower_rocker_tip);
  rb["leg"]["foot_lower_attach"] = Point(sc.closures.p_foot_lower_attach);
  rb["leg"]["knee_ratio"] = core::YamlNumber(sc.closures.knee_ratio);
  rb["spring"]["stiffness"] = core::YamlNumber(sc.spring.stiffness_Nm_per_rad);
  rb["spring"]["rest_angle_deg"] = core::YamlNumber(RadToDeg(sc.spring.rest_angle_rad));
  rb["spring"]["stored_energy"] = core::YamlNumber(sc.spring.stored_energy_J);
  rb["spring"]["hysteresis"] = core::YamlNumber(sc.spring.hysteresis);
  rb["stops"]["extension_deg"] = core::YamlNumber(RadToDeg(sc.stops.extension_angle_rad));
  rb["stops"]["compression_deg"] = core::YamlNumber(RadToDeg(sc.stops.compression_angle_rad));
  rb["stops"]["stiffness"] = core::YamlNumber(sc.stops.stiffness_Nm_per_rad);
  rb["stops"]["damping"] = core::YamlNumber(sc.stops.damping_Nms_per_rad);
  rb["joint"]["damping"] = core::YamlNumber(sc.joint.damping_Nms_per_rad);
  rb["joint"]["friction"] = core::YamlNumber(sc.joint.friction_Nm);
  rb["foot"]["segments"] = sc.foot.segments;
  rb["foot"]["tangential_stiffness"] = core::YamlNumber(sc.foot.tangential_stiffness_N_per_m);
  rb["foot"]["tangential_damping"] = core::YamlNumber(sc.foot.tangential_damping_Ns_per_m);
  rb["foot"]["pad_compliance"] = core::YamlNumber(sc.foot.pad_compliance_m_per_N);
  rb["kick_angle_deg"] = core::YamlNumber(RadToDeg(sc.kick_angle_rad));
  rb["drive"] = sc.drive;
  root["terrain"] = ToYaml(sc.terrain);
  if (sc.backend == "dem") root["dem"] = ToYaml(sc.dem);
  if (sc.backend == "rom" || sc.dt_given) root["simulation"]["dt"] = core::YamlNumber(sc.dt_s);
  root["simulation"]["gravity"] = core::YamlNumber(sc.gravity_mps2);
  root["simulation"]["publish_rate"] = core::YamlNumber(sc.publish_rate_hz);
  root["simulation"]["max_stance_time"] = core::YamlNumber(sc.hop.max_stance_s);
  root["simulation"]["flight_settle_time"] = core::YamlNumber(sc.hop.flight_settle_s);
  root["simulation"]["max_steps"] = sc.hop.max_steps;
  return root;
}

robot::HopperParams MakeHopperParams(const RobotScenario& sc) {
  return MakeHopperParams(sc, robot::LoadHopperModelFile(sc.ResolvedUrdfPath(), sc.closures));
}

robot::HopperParams MakeHopperParams(const RobotScenario& sc, const robot::HopperModel& model) {
  robot::HopperParams p;
  p.model = model;
  p.spring = sc.spring;
  p.stops = sc.stops;
  p.joint = sc.joint;
  p.foot = sc.foot;
  p.terrain = sc.terrain;
  p.gravity_mps2 = sc.gravity_mps2;
  p.dt_s = sc.dt_s;
  return p;
}

std::unique_ptr<robot::FootBed> MakeFootBed(const RobotScenario& sc, const robot::HopperModel& model,
                                            const dem::DemProgress& progress) {
  if (sc.backend != "dem") return nullptr;
  dem::DemPlateConfig c = MakeDemBedConfig(sc.dem, sc.gravity_mps2, sc.dt_given ? sc.dt_s : 0.0);
  c.plate_size_m = dem::Vec3(model.sole_length_m, model.sole_width_m, model.foot_thickness_m);
  c.plate_mass_kg = model.leg[static_cast<int>(robot::LegLink::kFoot)].mass_kg;
  UnderKey("dem", [&] { c.Validate(); });
  return std::make_unique<dem::DemFoot>(c, progress);
}

std::unique_ptr<robot::HopperDynamics> MakeHopper(const RobotScenario& sc, const dem::DemProgress& progress) {
  robot::HopperParams p = MakeHopperParams(sc);
  std::unique_ptr<robot::FootBed> bed = MakeFootBed(sc, p.model, progress);
  return std::make_unique<robot::HopperDynamics>(std::move(p), std::move(bed));
}

}  // namespace granular_hopper
