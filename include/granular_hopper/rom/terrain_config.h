// The reduced-order terrain as configured (the `terrain:` section of a scenario), and the one table of its laws.
//
// Every law is one entry of RomLawTable(): its YAML section, the diagnosis vocabulary's name for its physics, its
// parameters (key, unit, range, where a fit starts, how the robot's sole segments share it) and how it is built.
// Reading, writing, validation, recalibration, the candidate terms, the concealed-case generator and the robot all
// iterate that table, so a new law is one entry. Generic extra terms (extra_term.h) come as a list beside it.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <string>
#include <vector>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/yaml_reader.h"
#include "granular_hopper/rom/extra_term.h"
#include "granular_hopper/rom/terrain_law.h"

namespace granular_hopper::rom {

/// Every reduced-order law with an on/off switch; values of disabled laws are kept (a later fit may enable them).
/// Defaults: fitted to the LAMMPS anchor (40k bed, theta = 90 and 60 deg, ../shared/anchors), see
/// config/plate_rom.yaml.
struct RomTerrainConfig {
  struct Spring {
    bool enabled = true;
    double stiffness_N_per_m = 350.0;
  } spring;
  struct Plasticity {
    bool enabled = true;
    double unloading_stiffness_N_per_m = 2.0e6;
  } plasticity;
  struct Damper {
    bool enabled = true;
    double damping_Ns_per_m = 2.0;
  } damper;
  struct Inertial {
    bool enabled = true;
    double drag_Ns2_per_m2 = 300.0;
    double depth_gain_Ns2_per_m3 = 800.0;
  } inertial;
  struct AddedMass {
    bool enabled = false;
    double mass_per_depth_kg_per_m = 10.0;  // bulk density 1350 kg/m^3 x the 150 x 50 mm plate's area
  } added_mass;
  struct Friction {
    bool enabled = true;
    std::string mode = "fixed";  // "fixed", "table" or "power"
    double mu = 0.5;             // grain-plate material friction (Table I)
    double mu_max = 0.5;         // power: mu(theta) = mu_max cos(theta)^exponent
    double exponent = 1.0;
    // The paper's steady values (§III): 0.37 at 30 deg, 0.15 at 60 deg.
    std::vector<double> table_angle_deg{30.0, 60.0};
    std::vector<double> table_mu{0.37, 0.15};
  } friction;
  std::vector<ExtraTerm> extra_terms;  // generic terms, each acting whenever the body is in the bed
};

/// How the robot's sole segments share a coefficient: each of n segments carries 1/n of it (forces that add up
/// over the sole), or the foot has it whole (a coefficient of friction).
enum class SegmentShare : std::uint8_t { kDivided, kWhole };

struct RomParameterSpec {
  const char* key;       // under the law's section: "stiffness"
  const char* unit;      // SI
  core::Interval range;  // what the law accepts; reading and fitting stay inside it
  double start;          // where a fit of a law the config switched off starts when the config's value is unusable
  bool candidate;        // fitted when the diagnosis adds the law; false: set to 0 (a refinement of the law)
  SegmentShare share;
  double& (*slot)(RomTerrainConfig&);
  /// Whether the parameter is in use when its law is on (friction.mu only in fixed mode); null: always.
  bool (*in_use)(const RomTerrainConfig&) = nullptr;
};

struct RomLawSpec {
  const char* key;       // the YAML section under terrain: "spring"
  const char* term;      // the diagnosis vocabulary's name for adding this law ("" for none)
  const char* meaning;   // one line
  const char* formula;   // its force, for the report and the README
  const char* requires;  // a law this one needs enabled ("" for none)
  bool robot;            // whether the robot's foot contact has it
  bool& (*enabled)(RomTerrainConfig&);
  std::vector<RomParameterSpec> parameters;
  /// Validates the law's coefficients (whether enabled or not) and, when `add`, puts the law into `laws`.
  void (*build)(const RomTerrainConfig&, bool add, RomTerrainLaws& laws);
  /// Keys beyond enabled and the parameters (friction's mode and table); null for none.
  void (*read_more)(core::YamlReader& section, RomTerrainConfig& config) = nullptr;
  void (*write_more)(const RomTerrainConfig& config, YAML::Node& section) = nullptr;
};

const std::vector<RomLawSpec>& RomLawTable();
/// The law with this YAML key, or the one the diagnosis calls `term`; null if none.
const RomLawSpec* FindLaw(const std::string& key);
const RomLawSpec* LawOfTerm(const std::string& term);
/// "law.key", as configs, fits and reports spell a parameter ("spring.stiffness").
std::string ParameterName(const RomLawSpec& law, const RomParameterSpec& p);
/// The law and parameter a full name stands for; false if none.
bool FindParameter(const std::string& name, const RomLawSpec** law, const RomParameterSpec** p);

inline bool IsEnabled(const RomLawSpec& law, const RomTerrainConfig& c) {
  return law.enabled(const_cast<RomTerrainConfig&>(c));
}
inline double ValueOf(const RomParameterSpec& p, const RomTerrainConfig& c) {
  return p.slot(const_cast<RomTerrainConfig&>(c));
}

/// The index of the extra term with this name in config.extra_terms, or -1.
int FindExtraTerm(const RomTerrainConfig& config, const std::string& name);

/// Reads the terrain section: every law of the table and the extra terms; rejects unknown keys.
RomTerrainConfig ReadRomTerrainConfig(core::YamlReader reader);
YAML::Node ToYaml(const RomTerrainConfig& terrain);
/// Builds the laws of the enabled terms; a bad coefficient throws ConfigError naming its key.
RomTerrainLaws MakeRomTerrainLaws(const RomTerrainConfig& config);
/// The configuration of one of n sole segments: every kDivided coefficient and every normal extra term's coefficient
/// divided by n; friction and tangential terms whole (they act once, at the foot's centre of pressure).
RomTerrainConfig ShareAmong(const RomTerrainConfig& config, int segments);

}  // namespace granular_hopper::rom
