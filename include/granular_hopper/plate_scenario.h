// A plate-intrusion scenario as configured in config/*.yaml, and the backend it builds.
//
// This is the composition root of the core: it knows every backend. Loading is strict (unknown keys, wrong
// types and out-of-range values throw ConfigError naming the key), and ToYaml() writes the effective
// configuration back in the same schema, so a bag can carry the exact model it was simulated with.
#pragma once

#include <yaml-cpp/yaml.h>

#include <memory>
#include <string>
#include <vector>

#include "granular_hopper/core/plate_backend.h"
#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/core/yaml_reader.h"
#include "granular_hopper/dem/dem_plate.h"
#include "granular_hopper/rom/rom_plate.h"
#include "granular_hopper/rom/terrain_config.h"
#include "granular_hopper/rom/terrain_law.h"

namespace granular_hopper {

using rom::RomTerrainConfig;

struct SimulationConfig {
  double dt_s = 1.0e-5;  // ROM step; for the DEM only when dt_given (else from dem.time_step_fraction)
  bool dt_given = false;
  double post_drive_s = 0.05;  // observation after the drive ends (rebound, rest)
  double gravity_mps2 = 9.81;
  double publish_rate_hz = 1000.0;                       // sim-time rate of the node's state messages
  std::int64_t max_steps = core::kDefaultMaxTrialSteps;  // a trial that would take more is refused
};

/// The DEM backend's settings (backend: dem); plate geometry and gravity come from the shared sections.
struct DemConfig {
  dem::GrainSpec grain;
  double plate_friction = 0.50;
  dem::BedSpec bed;  // its grain, gravity and threads are filled from the other fields when the backend is built
  double plate_start_back_m = 0.0;
  double time_step_fraction = 0.19;
  double rest_time_max_s = 0.08;
  double added_mass_threshold = 0.5;
  double added_mass_reach_m = 0.05;
  int threads = 2;
  std::string cache_dir = "~/.cache/granular_hopper/beds";  // "none": no cache
};

struct PlateScenario {
  std::string backend = "rom";
  // Sections the config left out, so their defaults apply: loaders say so (a forgotten section must not pass
  // unnoticed), e.g. "terrain, simulation".
  std::vector<std::string> defaulted_sections;
  rom::PlateGeometry plate;
  RomTerrainConfig terrain;  // used by the rom backend (kept, and checked, for dem too)
  DemConfig dem;             // used by the dem backend
  SimulationConfig simulation;
};

/// The DEM plate configuration a scenario describes (cache_dir's "~" expanded from $HOME).
dem::DemPlateConfig MakeDemPlateConfig(const PlateScenario& scenario);
/// The bed, laws, step and threads of a dem section, without the plate's geometry and mass (the plate's or the
/// robot foot's); dt_override_s > 0 replaces the dem section's time-step fraction.
dem::DemPlateConfig MakeDemBedConfig(const DemConfig& dem, double gravity_mps2, double dt_override_s);
/// Of these top-level sections, those the config does not have.
std::vector<std::string> MissingSections(const YAML::Node& root, const std::vector<std::string>& sections);
/// "the config has no terrain, simulation section(s): their defaults apply" ("" when none is missing).
std::string DefaultedSectionsNote(const std::vector<std::string>& sections);
/// The dem section's reader and writer, shared by the plate and robot scenarios.
DemConfig ReadDemConfig(core::YamlReader reader);
YAML::Node ToYaml(const DemConfig& dem);

/// Reads and validates a scenario; source names the file or parameter namespace in error messages.
PlateScenario LoadPlateScenario(const YAML::Node& root, const std::string& source);
PlateScenario LoadPlateScenarioFile(const std::string& path);
YAML::Node ToYaml(const PlateScenario& scenario);

// The terrain section alone (also used by the robot scenario): rom/terrain_config.h.
using rom::MakeRomTerrainLaws;
using rom::ReadRomTerrainConfig;
using rom::ToYaml;

/// Builds the backend; for the DEM that prepares (or loads) the bed, which can take minutes: progress reports it.
std::unique_ptr<core::PlateBackend> MakePlateBackend(const PlateScenario& scenario,
                                                     const dem::DemProgress& progress = nullptr);
/// Checks everything MakePlateBackend would, without preparing a bed.
void ValidateScenario(const PlateScenario& scenario);

}  // namespace granular_hopper
