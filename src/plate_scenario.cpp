#include "granular_hopper/plate_scenario.h"

#include <cstdlib>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/core/yaml_reader.h"

namespace granular_hopper {

using core::ConfigError;
using core::Interval;
using core::UnderKey;
using core::YamlReader;

namespace {

// Each field of a DEM spec's list, read under its key with its range (the error names the key path).
template <typename Spec>
void ReadFields(YamlReader& r, const std::vector<dem::SpecField<Spec>>& fields, Spec* s) {
  for (const dem::SpecField<Spec>& f : fields) {
    if (f.integer) {
      f.set(*s, static_cast<double>(
                    r.Integer(f.key, std::llround(f.get(*s)), std::llround(f.range.lo), std::llround(f.range.hi))));
    } else {
      f.set(*s, r.Number(f.key, f.get(*s), f.range, f.unit));
    }
  }
}

template <typename Spec>
void WriteFields(const Spec& s, const std::vector<dem::SpecField<Spec>>& fields, YAML::Node node) {
  for (const dem::SpecField<Spec>& f : fields) node[f.key] = core::YamlNumber(f.get(s));
}

}  // namespace

DemConfig ReadDemConfig(YamlReader r) {
  DemConfig c;
  const Interval any = Interval::Any();
  {
    YamlReader g = r.Child("grain");
    ReadFields(g, dem::GrainSpecFields(), &c.grain);
    // The plate's grain friction belongs to the plate's contact, not to the bed it is prepared in.
    c.plate_friction = g.Number("plate_friction", c.plate_friction, any, "");  // the grain-plate law checks it
    g.RejectUnknownKeys();
  }
  {
    YamlReader b = r.Child("bed");
    dem::BedSpec& s = c.bed;
    if (b.Has("box")) {
      const std::vector<double> box = b.NumberList("box", Interval::Positive(), "m");
      if (box.size() != 3) {
        throw ConfigError("config '" + b.KeyPath("box") + "' has " + std::to_string(box.size()) +
                          " entries; expected [length x, width y, height z] in m");
      }
      s.box_size_m = dem::Vec3(box[0], box[1], box[2]);
    } else {
      b.Child("box");
    }
    ReadFields(b, dem::BedSpecFields(), &s);
    b.RejectUnknownKeys();
  }
  c.plate_start_back_m = r.Number("plate_start_back", c.plate_start_back_m, any, "m");
  c.time_step_fraction = r.Number("time_step_fraction", c.time_step_fraction, any, "");
  c.rest_time_max_s = r.Number("rest_time_max", c.rest_time_max_s, any, "s");
  {
    YamlReader a = r.Child("added_mass");
    c.added_mass_threshold = a.Number("threshold", c.added_mass_threshold, any, "");
    c.added_mass_reach_m = a.Number("reach", c.added_mass_reach_m, any, "m");
    a.RejectUnknownKeys();
  }
  c.threads = static_cast<int>(r.Integer("threads", c.threads, 1, 1024));
  c.cache_dir = r.String("cache_dir", c.cache_dir, {});
  r.RejectUnknownKeys();
  return c;
}

dem::DemPlateConfig MakeDemPlateConfig(const PlateScenario& sc) {
  dem::DemPlateConfig c =
      MakeDemBedConfig(sc.dem, sc.simulation.gravity_mps2, sc.simulation.dt_given ? sc.simulation.dt_s : 0.0);
  c.plate_mass_kg = sc.plate.mass_kg;
  c.plate_size_m = dem::Vec3(sc.plate.length_m, sc.plate.width_m, sc.plate.thickness_m);
  return c;
}

dem::DemPlateConfig MakeDemBedConfig(const DemConfig& d, double gravity_mps2, double dt_override_s) {
  dem::DemPlateConfig c;
  c.bed = d.bed;
  c.bed.grain = d.grain;
  c.bed.threads = d.threads;
  c.threads = d.threads;
  c.bed.gravity_mps2 = gravity_mps2;
  c.plate_friction = d.plate_friction;
  c.plate_start_back_m = d.plate_start_back_m;
  c.time_step_fraction = d.time_step_fraction;
  c.rest_time_max_s = d.rest_time_max_s;
  c.added_mass_threshold = d.added_mass_threshold;
  c.added_mass_reach_m = d.added_mass_reach_m;
  c.dt_override_s = dt_override_s;
  if (d.cache_dir != "none") {
    c.cache_dir = d.cache_dir;
    if (c.cache_dir.rfind("~/", 0) == 0) {
      const char* home = std::getenv("HOME");
      c.cache_dir = std::string(home ? home : "/tmp") + c.cache_dir.substr(1);
    }
  }
  return c;
}

std::vector<std::string> MissingSections(const YAML::Node& root, const std::vector<std::string>& sections) {
  std::vector<std::string> missing;
  for (const std::string& s : sections) {
    if (!root.IsMap() || !root[s].IsDefined() || root[s].IsNull()) missing.push_back(s);
  }
  return missing;
}

std::string DefaultedSectionsNote(const std::vector<std::string>& sections) {
  if (sections.empty()) return "";
  std::string list;
  for (const std::string& s : sections) list += (list.empty() ? "" : ", ") + s;
  return "the config has no " + list + " section" + (sections.size() > 1 ? "s" : "") + ": " +
         (sections.size() > 1 ? "their" : "its") + " defaults apply";
}

PlateScenario LoadPlateScenario(const YAML::Node& root, const std::string& source) {
  try {
    PlateScenario sc;
    YamlReader r(root, "");
    sc.backend = r.String("backend", sc.backend, {"rom", "dem"});
    sc.defaulted_sections = MissingSections(root, {"plate", sc.backend == "dem" ? "dem" : "terrain", "simulation"});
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
    sc.terrain = ReadRomTerrainConfig(r.Child("terrain"));
    sc.dem = ReadDemConfig(r.Child("dem"));
    {
      YamlReader s = r.Child("simulation");
      SimulationConfig& sim = sc.simulation;
      sim.dt_given = s.Has("dt");
      sim.dt_s = s.Number("dt", sim.dt_s, Interval::Positive(), "s");
      sim.post_drive_s = s.Number("post_drive_duration", sim.post_drive_s, Interval::Closed(0.0, 60.0), "s");
      sim.gravity_mps2 = s.Number("gravity", sim.gravity_mps2, Interval::Closed(0.0, 1000.0), "m/s^2");
      sim.publish_rate_hz = s.Number("publish_rate", sim.publish_rate_hz, Interval::OpenClosed(0.0, 1e6), "Hz");
      sim.max_steps = s.Integer("max_steps", sim.max_steps, 1, 1000000000000LL);
      s.RejectUnknownKeys();
    }
    r.RejectUnknownKeys();
    ValidateScenario(sc);
    return sc;
  } catch (const ConfigError& e) {
    throw ConfigError(source + ": " + e.what());
  }
}

PlateScenario LoadPlateScenarioFile(const std::string& path) {
  return LoadPlateScenario(core::LoadYamlFile(path), "'" + path + "'");
}

YAML::Node ToYaml(const DemConfig& d) {
  YAML::Node dem;
  const dem::GrainSpec& g = d.grain;
  WriteFields(g, dem::GrainSpecFields(), dem["grain"]);
  dem["grain"]["plate_friction"] = core::YamlNumber(d.plate_friction);
  const dem::BedSpec& b = d.bed;
  dem["bed"]["box"] = core::YamlNumberList({b.box_size_m.x(), b.box_size_m.y(), b.box_size_m.z()});
  WriteFields(b, dem::BedSpecFields(), dem["bed"]);
  dem["plate_start_back"] = core::YamlNumber(d.plate_start_back_m);
  dem["time_step_fraction"] = core::YamlNumber(d.time_step_fraction);
  dem["rest_time_max"] = core::YamlNumber(d.rest_time_max_s);
  dem["added_mass"]["threshold"] = core::YamlNumber(d.added_mass_threshold);
  dem["added_mass"]["reach"] = core::YamlNumber(d.added_mass_reach_m);
  dem["threads"] = core::YamlNumber(d.threads);
  dem["cache_dir"] = d.cache_dir;
  return dem;
}

YAML::Node ToYaml(const PlateScenario& sc) {
  YAML::Node root;
  root["backend"] = sc.backend;
  root["plate"]["mass"] = core::YamlNumber(sc.plate.mass_kg);
  root["plate"]["length"] = core::YamlNumber(sc.plate.length_m);
  root["plate"]["width"] = core::YamlNumber(sc.plate.width_m);
  root["plate"]["thickness"] = core::YamlNumber(sc.plate.thickness_m);
  root["terrain"] = ToYaml(sc.terrain);
  if (sc.backend == "dem") root["dem"] = ToYaml(sc.dem);
  if (sc.backend == "rom" || sc.simulation.dt_given) root["simulation"]["dt"] = core::YamlNumber(sc.simulation.dt_s);
  root["simulation"]["post_drive_duration"] = core::YamlNumber(sc.simulation.post_drive_s);
  root["simulation"]["gravity"] = core::YamlNumber(sc.simulation.gravity_mps2);
  root["simulation"]["publish_rate"] = core::YamlNumber(sc.simulation.publish_rate_hz);
  root["simulation"]["max_steps"] = sc.simulation.max_steps;
  return root;
}

namespace {

std::unique_ptr<rom::RomPlate> MakeRomPlate(const PlateScenario& sc) {
  rom::RomTerrain terrain(UnderKey("terrain", [&] { return rom::RomTerrain(MakeRomTerrainLaws(sc.terrain)); }));
  return UnderKey("simulation.dt", [&] {
    return std::make_unique<rom::RomPlate>(sc.plate, std::move(terrain), sc.simulation.dt_s,
                                           sc.simulation.gravity_mps2);
  });
}

}  // namespace

void ValidateScenario(const PlateScenario& sc) {
  UnderKey("plate", [&] {
    sc.plate.Validate();
    return 0;
  });
  if (sc.backend == "rom") {
    MakeRomPlate(sc);
    return;
  }
  // The ROM terrain section is still checked, so a bad value there cannot hide until someone switches backend.
  UnderKey("terrain", [&] { return rom::RomTerrain(MakeRomTerrainLaws(sc.terrain)); });
  const dem::DemPlateConfig c = MakeDemPlateConfig(sc);
  UnderKey("dem", [&] {
    c.Validate();
    return 0;
  });
}

std::unique_ptr<core::PlateBackend> MakePlateBackend(const PlateScenario& sc, const dem::DemProgress& progress) {
  if (sc.backend == "rom") return MakeRomPlate(sc);
  ValidateScenario(sc);
  return std::make_unique<dem::DemPlate>(MakeDemPlateConfig(sc), progress);
}

}  // namespace granular_hopper
