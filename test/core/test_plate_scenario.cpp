#include <gtest/gtest.h>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/yaml_reader.h"
#include "granular_hopper/plate_scenario.h"

#ifndef GRANULAR_HOPPER_SOURCE_DIR
#error "GRANULAR_HOPPER_SOURCE_DIR must point at the package"
#endif

namespace granular_hopper {
namespace {

using core::ConfigError;
using core::ParseYaml;

std::string MessageOf(const std::string& yaml) {
  try {
    LoadPlateScenario(ParseYaml(yaml, "test"), "'test.yaml'");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(PlateScenario, ShippedConfigLoadsAndMatchesTheBuiltInDefaults) {
  const PlateScenario file = LoadPlateScenarioFile(std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/config/plate_rom.yaml");
  const PlateScenario defaults = LoadPlateScenario(YAML::Node(), "defaults");
  EXPECT_EQ(core::EmitYaml(ToYaml(file)), core::EmitYaml(ToYaml(defaults)));
  EXPECT_EQ(file.terrain.friction.mode, "fixed");
  EXPECT_DOUBLE_EQ(file.terrain.friction.mu, 0.5);
}

TEST(PlateScenario, YamlRoundTripIsExact) {
  PlateScenario sc;
  sc.plate.mass_kg = 0.1 + 0.2;  // not representable briefly
  sc.terrain.spring.stiffness_N_per_m = 1.0 / 3.0 * 1000.0;
  sc.terrain.friction.mode = "table";
  sc.terrain.friction.table_angle_deg = {10.0, 45.5, 80.0};
  sc.terrain.friction.table_mu = {0.4, 0.2, 0.05};
  sc.terrain.damper.enabled = false;
  sc.simulation.dt_s = 3.3e-6;
  const std::string text = core::EmitYaml(ToYaml(sc));
  const PlateScenario back = LoadPlateScenario(ParseYaml(text, "round trip"), "round trip");
  EXPECT_EQ(back.plate.mass_kg, sc.plate.mass_kg);
  EXPECT_EQ(back.terrain.spring.stiffness_N_per_m, sc.terrain.spring.stiffness_N_per_m);
  EXPECT_EQ(back.terrain.friction.table_angle_deg, sc.terrain.friction.table_angle_deg);
  EXPECT_EQ(back.terrain.friction.table_mu, sc.terrain.friction.table_mu);
  EXPECT_FALSE(back.terrain.damper.enabled);
  EXPECT_EQ(back.simulation.dt_s, sc.simulation.dt_s);
  EXPECT_EQ(core::EmitYaml(ToYaml(back)), text);
}

TEST(PlateScenario, BadInputNamesTheKeyTheValueAndTheRange) {
  EXPECT_NE(MessageOf("plate: {mass: -0.5}").find("plate mass = -0.5 kg is out of range: expected [0.001, 100] kg"),
            std::string::npos)
      << MessageOf("plate: {mass: -0.5}");
  EXPECT_NE(MessageOf("plate: {mass: 0}").find("config 'plate'"), std::string::npos);
  EXPECT_NE(MessageOf("terrain: {spring: {stifness: 10}}").find("did you mean 'stiffness'"), std::string::npos);
  EXPECT_NE(MessageOf("terrain: {spring: {stiffness: soft}}").find("'terrain.spring.stiffness' is 'soft'"),
            std::string::npos);
  EXPECT_NE(MessageOf("terrian: {}").find("'terrian' is not a known key"), std::string::npos);
  EXPECT_NE(MessageOf("terrain: {friction: {mode: wobbly}}").find("expected one of: fixed, table"), std::string::npos);
  EXPECT_NE(MessageOf("terrain: {friction: {mu: 3}}").find("terrain.friction.mu"), std::string::npos);
  EXPECT_NE(MessageOf("terrain: {friction: {table: {angle_deg: [60, 30], mu: [0.1, 0.2]}}}").find("sorted"),
            std::string::npos);
  EXPECT_NE(MessageOf("simulation: {dt: 0.01}").find("critical step"), std::string::npos);
  EXPECT_NE(MessageOf("terrain: {spring: {enabled: false}}").find("plasticity is enabled without the spring"),
            std::string::npos);
  EXPECT_NE(MessageOf("backend: lbm").find("expected one of: rom"), std::string::npos);
  // The source is named, so a user knows which file to fix.
  EXPECT_EQ(MessageOf("plate: {mass: -1}").rfind("'test.yaml': ", 0), 0u);
}

TEST(PlateScenario, SectionsLeftOutAreListedForTheWarning) {
  const PlateScenario sc = LoadPlateScenario(core::ParseYaml("plate: {mass: 0.5}\n", "t"), "t");
  EXPECT_EQ(sc.defaulted_sections, (std::vector<std::string>{"terrain", "simulation"}));
  EXPECT_EQ(DefaultedSectionsNote(sc.defaulted_sections),
            "the config has no terrain, simulation sections: their defaults apply");
  const PlateScenario dem = LoadPlateScenario(core::ParseYaml("backend: dem\n", "t"), "t");
  EXPECT_EQ(dem.defaulted_sections, (std::vector<std::string>{"plate", "dem", "simulation"}));
  EXPECT_TRUE(LoadPlateScenarioFile(std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/config/plate_rom.yaml")
                  .defaulted_sections.empty());
  EXPECT_EQ(DefaultedSectionsNote({}), "");
}

TEST(PlateScenario, DisabledLawsAreLeftOutOfTheTerrain) {
  PlateScenario sc;
  sc.terrain.inertial.enabled = false;
  sc.terrain.friction.enabled = false;
  const rom::RomTerrainLaws laws = MakeRomTerrainLaws(sc.terrain);
  EXPECT_TRUE(laws.spring.has_value());
  EXPECT_FALSE(laws.inertial.has_value());
  EXPECT_FALSE(laws.friction.has_value());
  sc.terrain.friction.enabled = true;
  sc.terrain.friction.mode = "table";
  EXPECT_TRUE(MakeRomTerrainLaws(sc.terrain).friction->is_table());
}

}  // namespace
}  // namespace granular_hopper
