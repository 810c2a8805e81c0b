#include "granular_hopper/plate_scenario.h"

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/core/yaml_reader.h"

namespace granular_hopper {

using core::ConfigError;
using core::FormatNumber;
using core::Interval;
using core::YamlReader;

namespace {

// Numbers as the shortest text that reads back exactly, so the emitted YAML is both clean and lossless.
YAML::Node Num(double v) { return YAML::Node(FormatNumber(v)); }

YAML::Node NumList(const std::vector<double>& values) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (double v : values) n.push_back(Num(v));
  n.SetStyle(YAML::EmitterStyle::Flow);
  return n;
}

// Runs a law's own validation and reports its failure under the config key it came from.
template <typename F>
auto UnderKey(const std::string& key, F&& make) -> decltype(make()) {
  try {
    return make();
  } catch (const ConfigError&) {
    throw;  // already names its key
  } catch (const core::InvalidArgument& e) {
    throw ConfigError("config '" + key + "': " + e.what());
  }
}

RomTerrainConfig ReadTerrain(YamlReader r) {
  RomTerrainConfig c;
  const Interval any = Interval::Any();
  {
    YamlReader s = r.Child("spring");
    c.spring.enabled = s.Bool("enabled", c.spring.enabled);
    c.spring.stiffness_N_per_m = s.Number("stiffness", c.spring.stiffness_N_per_m, any, "N/m");
    s.RejectUnknownKeys();
  }
  {
    YamlReader s = r.Child("plasticity");
    c.plasticity.enabled = s.Bool("enabled", c.plasticity.enabled);
    c.plasticity.unloading_stiffness_N_per_m =
        s.Number("unloading_stiffness", c.plasticity.unloading_stiffness_N_per_m, any, "N/m");
    s.RejectUnknownKeys();
  }
  {
    YamlReader s = r.Child("damper");
    c.damper.enabled = s.Bool("enabled", c.damper.enabled);
    c.damper.damping_Ns_per_m = s.Number("damping", c.damper.damping_Ns_per_m, any, "N s/m");
    s.RejectUnknownKeys();
  }
  {
    YamlReader s = r.Child("inertial");
    c.inertial.enabled = s.Bool("enabled", c.inertial.enabled);
    c.inertial.drag_Ns2_per_m2 = s.Number("drag", c.inertial.drag_Ns2_per_m2, any, "N s^2/m^2");
    c.inertial.depth_gain_Ns2_per_m3 = s.Number("depth_gain", c.inertial.depth_gain_Ns2_per_m3, any, "N s^2/m^3");
    s.RejectUnknownKeys();
  }
  {
    YamlReader s = r.Child("friction");
    c.friction.enabled = s.Bool("enabled", c.friction.enabled);
    c.friction.mode = s.String("mode", c.friction.mode, {"fixed", "table"});
    c.friction.mu = s.Number("mu", c.friction.mu, any, "");
    if (s.Has("table")) {
      YamlReader t = s.Child("table");
      c.friction.table_angle_deg = t.NumberList("angle_deg", any, "deg");
      c.friction.table_mu = t.NumberList("mu", any, "");
      t.RejectUnknownKeys();
    } else {
      s.Child("table");  // an absent table keeps the paper's values
    }
    s.RejectUnknownKeys();
  }
  r.RejectUnknownKeys();
  return c;
}

}  // namespace

rom::RomTerrainLaws MakeRomTerrainLaws(const RomTerrainConfig& c) {
  // Every coefficient is validated, enabled or not: a disabled law keeps values a later fit may start from.
  const auto spring = UnderKey("terrain.spring", [&] { return rom::DepthSpring(c.spring.stiffness_N_per_m); });
  const auto plastic =
      UnderKey("terrain.plasticity", [&] { return rom::PlasticUnloading(c.plasticity.unloading_stiffness_N_per_m); });
  const auto damper = UnderKey("terrain.damper", [&] { return rom::ViscousDamper(c.damper.damping_Ns_per_m); });
  const auto inertial = UnderKey("terrain.inertial", [&] {
    return rom::InertialDrag(c.inertial.drag_Ns2_per_m2, c.inertial.depth_gain_Ns2_per_m3);
  });
  const auto fixed = UnderKey("terrain.friction.mu", [&] { return rom::CoulombFriction::Fixed(c.friction.mu); });
  const auto table = UnderKey("terrain.friction.table", [&] {
    std::vector<double> rad;
    for (double deg : c.friction.table_angle_deg) rad.push_back(core::DegToRad(deg));
    return rom::CoulombFriction::Table(rom::FrictionTable(rad, c.friction.table_mu));
  });

  rom::RomTerrainLaws laws;
  if (c.spring.enabled) laws.spring = spring;
  if (c.plasticity.enabled) laws.plasticity = plastic;
  if (c.damper.enabled) laws.damper = damper;
  if (c.inertial.enabled) laws.inertial = inertial;
  if (c.friction.enabled) laws.friction = c.friction.mode == "table" ? table : fixed;
  return laws;
}

PlateScenario LoadPlateScenario(const YAML::Node& root, const std::string& source) {
  try {
    PlateScenario sc;
    YamlReader r(root, "");
    sc.backend = r.String("backend", sc.backend, {"rom"});
    {
      YamlReader p = r.Child("plate");
      const Interval any = Interval::Any();
      sc.plate.mass_kg = p.Number("mass", sc.plate.mass_kg, any, "kg");
      sc.plate.length_m = p.Number("length", sc.plate.length_m, any, "m");
      sc.plate.width_m = p.Number("width", sc.plate.width_m, any, "m");
      sc.plate.thickness_m = p.Number("thickness", sc.plate.thickness_m, any, "m");
      p.RejectUnknownKeys();
      UnderKey("plate", [&] {
        sc.plate.Validate();
        return 0;
      });
    }
    sc.terrain = ReadTerrain(r.Child("terrain"));
    {
      YamlReader s = r.Child("simulation");
      SimulationConfig& sim = sc.simulation;
      sim.dt_s = s.Number("dt", sim.dt_s, Interval::Positive(), "s");
      sim.post_drive_s = s.Number("post_drive_duration", sim.post_drive_s, Interval::Closed(0.0, 3600.0), "s");
      sim.gravity_mps2 = s.Number("gravity", sim.gravity_mps2, Interval::Closed(0.0, 1000.0), "m/s^2");
      sim.publish_rate_hz = s.Number("publish_rate", sim.publish_rate_hz, Interval::OpenClosed(0.0, 1e6), "Hz");
      s.RejectUnknownKeys();
    }
    r.RejectUnknownKeys();
    MakePlateBackend(sc);  // cross-checks: laws, plasticity vs spring, dt vs the critical step
    return sc;
  } catch (const ConfigError& e) {
    throw ConfigError(source + ": " + e.what());
  }
}

PlateScenario LoadPlateScenarioFile(const std::string& path) {
  return LoadPlateScenario(core::LoadYamlFile(path), "'" + path + "'");
}

YAML::Node ToYaml(const PlateScenario& sc) {
  YAML::Node root;
  root["backend"] = sc.backend;
  root["plate"]["mass"] = Num(sc.plate.mass_kg);
  root["plate"]["length"] = Num(sc.plate.length_m);
  root["plate"]["width"] = Num(sc.plate.width_m);
  root["plate"]["thickness"] = Num(sc.plate.thickness_m);
  const RomTerrainConfig& t = sc.terrain;
  YAML::Node terrain = root["terrain"];
  terrain["spring"]["enabled"] = t.spring.enabled;
  terrain["spring"]["stiffness"] = Num(t.spring.stiffness_N_per_m);
  terrain["plasticity"]["enabled"] = t.plasticity.enabled;
  terrain["plasticity"]["unloading_stiffness"] = Num(t.plasticity.unloading_stiffness_N_per_m);
  terrain["damper"]["enabled"] = t.damper.enabled;
  terrain["damper"]["damping"] = Num(t.damper.damping_Ns_per_m);
  terrain["inertial"]["enabled"] = t.inertial.enabled;
  terrain["inertial"]["drag"] = Num(t.inertial.drag_Ns2_per_m2);
  terrain["inertial"]["depth_gain"] = Num(t.inertial.depth_gain_Ns2_per_m3);
  terrain["friction"]["enabled"] = t.friction.enabled;
  terrain["friction"]["mode"] = t.friction.mode;
  terrain["friction"]["mu"] = Num(t.friction.mu);
  terrain["friction"]["table"]["angle_deg"] = NumList(t.friction.table_angle_deg);
  terrain["friction"]["table"]["mu"] = NumList(t.friction.table_mu);
  root["simulation"]["dt"] = Num(sc.simulation.dt_s);
  root["simulation"]["post_drive_duration"] = Num(sc.simulation.post_drive_s);
  root["simulation"]["gravity"] = Num(sc.simulation.gravity_mps2);
  root["simulation"]["publish_rate"] = Num(sc.simulation.publish_rate_hz);
  return root;
}

std::unique_ptr<core::PlateBackend> MakePlateBackend(const PlateScenario& sc) {
  rom::RomTerrain terrain(UnderKey("terrain", [&] { return rom::RomTerrain(MakeRomTerrainLaws(sc.terrain)); }));
  return UnderKey("simulation.dt", [&] {
    return std::make_unique<rom::RomPlate>(sc.plate, std::move(terrain), sc.simulation.dt_s,
                                           sc.simulation.gravity_mps2);
  });
}

}  // namespace granular_hopper
