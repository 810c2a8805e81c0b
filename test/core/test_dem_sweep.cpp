// dem_sweep's core: trials at several angles on one bed, the steady statistics and the files it writes.
#include <gtest/gtest.h>

#include <unistd.h>

#include <fstream>
#include <sstream>

#include "../test_util.h"
#include "granular_hopper/dem/sweep.h"
#include "granular_hopper/plate_scenario.h"

namespace granular_hopper::dem {
namespace {

TEST(DemSweep, RunsEveryAngleAndWritesTheTableTheRomReads) {
  const PlateScenario sc =
      LoadPlateScenarioFile(std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/test/config/dem_tiny.yaml");
  SweepOptions o;
  o.angles_deg = {90.0, 45.0};
  o.f_max_N = 60.0;
  o.t_end_s = 0.03;
  o.post_drive_s = 0.005;
  const std::vector<SweepTrial> trials = RunSweep(MakeDemPlateConfig(sc), o);
  ASSERT_EQ(trials.size(), 2u);
  for (const SweepTrial& t : trials) {
    EXPECT_GT(t.samples.size(), 50u);
    EXPECT_EQ(t.slices.size(), 2u);  // t_end / 2 and t_end
    EXPECT_GT(t.peak_speed_mps, 0.0);
    EXPECT_GT(t.final_depth_m, 0.0);
    EXPECT_GE(t.mu_eff_steady, 0.0);
    EXPECT_LE(t.mu_eff_steady, 0.5 + 1e-9);
    EXPECT_FALSE(t.slices[0].grains.empty());
  }
  EXPECT_NEAR(trials[0].start_back_m, 0.0, 1e-12);  // 90 deg starts centred
  EXPECT_GT(trials[1].start_back_m, 0.0);           // an inclined kick starts further back

  const std::string dir = "/tmp/granular_hopper_sweep_" + std::to_string(::getpid());
  ASSERT_EQ(std::system(("mkdir -p " + dir).c_str()), 0);
  WriteSweep(trials, dir, "test");
  const std::string table = gh_test::Slurp(dir + "/sweep.csv");
  EXPECT_EQ(table.substr(0, table.find('\n')),
            "angle_deg,final_depth_m,peak_speed_mps,mu_eff_steady,added_mass_kg,added_mass_thickness_m,"
            "added_mass_offset_m");
  EXPECT_EQ(std::count(table.begin(), table.end(), '\n'), 3);
  // The friction table is sorted by angle, as the ROM's table must be, and loads into a ROM scenario.
  const YAML::Node ft = YAML::LoadFile(dir + "/friction_table.yaml");
  ASSERT_EQ(ft["angle_deg"].size(), 2u);
  EXPECT_LT(ft["angle_deg"][0].as<double>(), ft["angle_deg"][1].as<double>());
  PlateScenario rom;
  rom.terrain.friction.mode = "table";
  rom.terrain.friction.table_angle_deg = ft["angle_deg"].as<std::vector<double>>();
  rom.terrain.friction.table_mu = ft["mu"].as<std::vector<double>>();
  EXPECT_NO_THROW(ValidateScenario(rom));
  EXPECT_NE(gh_test::Slurp(dir + "/trial_45.csv").find("t,F_drive,s_axis,v_axis"), std::string::npos);
  EXPECT_NE(gh_test::Slurp(dir + "/field_45_t15ms.csv").find("x,z,radius,v_norm"), std::string::npos);
  std::system(("rm -rf " + dir).c_str());
}

}  // namespace
}  // namespace granular_hopper::dem
