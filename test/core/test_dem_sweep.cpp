// dem_sweep's core: trials at several angles on one bed, the steady statistics and the files it writes.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "../test_util.h"
#include "granular_hopper/core/stop.h"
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
    // The plate stayed inside the box, above the floor, short of the end walls.
    EXPECT_GT(t.floor_clearance_m, 0.0);
    EXPECT_LT(t.floor_clearance_m, sc.dem.bed.box_size_m.z());
    EXPECT_GT(t.end_wall_clearance_m, 0.0);
    EXPECT_LT(t.end_wall_clearance_m, 0.5 * sc.dem.bed.box_size_m.x());
    EXPECT_GE(t.mu_total_steady, 0.0);
  }
  EXPECT_NEAR(trials[0].start_back_m, 0.0, 1e-12);  // 90 deg starts centred
  EXPECT_GT(trials[1].start_back_m, 0.0);           // an inclined kick starts further back

  const std::string dir = "/tmp/granular_hopper_sweep_" + std::to_string(::getpid());
  ASSERT_EQ(std::system(("mkdir -p " + dir).c_str()), 0);
  WriteSweep(trials, dir, "test");
  const std::string table = gh_test::Slurp(dir + "/sweep.csv");
  EXPECT_EQ(table.substr(0, table.find('\n')),
            "angle_deg,final_depth_m,peak_speed_mps,mu_eff_steady,added_mass_kg,added_mass_thickness_m,"
            "added_mass_offset_m,mu_total_steady,floor_clearance_m,end_wall_clearance_m");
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

// A plate pushed 0.1 m along a 60 deg axis in a known box: the steady window's two friction ratios and the
// closest approaches, worked by hand.
TEST(DemSweep, TheSummaryReadsBothFrictionRatiosAndTheClosestApproachToFloorAndEndWalls) {
  SweepTrial t;
  t.angle_deg = 60.0;
  t.profile = core::KickoffProfile::HalfSine(100.0, 0.1, core::DegToRad(60.0));
  const double c = std::cos(core::DegToRad(60.0)), s = std::sin(core::DegToRad(60.0));
  for (int k = 0; k <= 120; ++k) {
    TrialSample q;
    q.state.t_s = 1e-3 * k;
    const bool steady = k >= 30 && k <= 70;
    q.state.v_axis_mps = steady ? 1.0 : 0.2;  // the steady window: 30-70 ms
    q.state.s_axis_m = std::min(0.1, 1e-3 * k);
    q.state.p_WPo_m = Vec3(c * q.state.s_axis_m, 0.0, -s * q.state.s_axis_m);
    // Inside the steady window these loads; outside, loads that would spoil both ratios.
    q.state.f_friction_N = steady ? 1.0 : 9.0;
    q.state.n_bottom_N = steady ? 4.0 : 1.0;
    q.state.F_Po_W_N = steady ? Vec3(3.0, 4.0, 10.0) : Vec3(50.0, 0.0, 1.0);
    t.samples.push_back(q);
  }
  SummarizeSweepTrial(t);
  EXPECT_NEAR(t.mu_eff_steady, 0.25, 1e-12);
  EXPECT_NEAR(t.mu_total_steady, 0.5, 1e-12);  // |(3, 4)| / 10
  // No geometry: no clearances, rather than made-up ones.
  EXPECT_TRUE(std::isnan(t.floor_clearance_m));
  EXPECT_TRUE(std::isnan(t.end_wall_clearance_m));

  t.geometry.box_size_m = Vec3(0.4, 0.15, 0.2);
  t.geometry.plate_size_m = Vec3(0.15, 0.05, 0.01);
  t.geometry.p_BW_m = Vec3(0.2, 0.075, 0.14);
  SummarizeSweepTrial(t);
  EXPECT_NEAR(t.floor_clearance_m, 0.14 - 0.1 * s, 1e-12);                    // at the deepest point
  EXPECT_NEAR(t.end_wall_clearance_m, 0.4 - (0.2 + 0.1 * c + 0.075), 1e-12);  // ahead, at the end
  t.geometry.p_BW_m.x() = 0.08;  // started near the back wall: behind, at the start
  SummarizeSweepTrial(t);
  EXPECT_NEAR(t.end_wall_clearance_m, 0.08 - 0.075, 1e-12);
  // Both clearances are under a 60 mm reach (53 mm to the floor, 5 mm behind): one warning for each, naming it.
  const std::vector<std::string> w = BoxWarnings({t}, 0.06);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_NE(w[0].find("at 60 deg the plate came within 53 mm of the floor"), std::string::npos) << w[0];
  EXPECT_NE(w[1].find("within 5 mm of the end wall"), std::string::npos) << w[1];
  EXPECT_TRUE(BoxWarnings({t}, 0.004).empty());
  t.geometry = TrialGeometry{};  // unknown: no clearances, so nothing to warn of
  SummarizeSweepTrial(t);
  EXPECT_TRUE(BoxWarnings({t}, 0.06).empty());
}

// Every sample's plate state and added mass, and every slice's grains, exactly.
void ExpectSameTrials(const std::vector<SweepTrial>& a, const std::vector<SweepTrial>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].samples.size(), b[k].samples.size()) << what << ", trial " << k;
    for (std::size_t q = 0; q < a[k].samples.size(); ++q) {
      const core::PlateState &x = a[k].samples[q].state, &y = b[k].samples[q].state;
      ASSERT_TRUE(x.t_s == y.t_s && x.s_axis_m == y.s_axis_m && x.v_axis_mps == y.v_axis_mps &&
                  x.p_WPo_m == y.p_WPo_m && x.F_Po_W_N == y.F_Po_W_N && x.n_bottom_N == y.n_bottom_N &&
                  x.f_friction_N == y.f_friction_N && a[k].samples[q].phase == b[k].samples[q].phase)
          << what << ", trial " << k << ", sample " << q;
      const AddedMassRegion &m = a[k].samples[q].added_mass, &n = b[k].samples[q].added_mass;
      ASSERT_TRUE(m.grains == n.grains &&
                  (m.mass_kg == n.mass_kg || (m.mass_kg != m.mass_kg && n.mass_kg != n.mass_kg)))
          << what << ", trial " << k << ", sample " << q;
    }
    ASSERT_EQ(a[k].slices.size(), b[k].slices.size()) << what;
    for (std::size_t q = 0; q < a[k].slices.size(); ++q) {
      ASSERT_EQ(a[k].slices[q].grains.size(), b[k].slices[q].grains.size()) << what;
      for (std::size_t g = 0; g < a[k].slices[q].grains.size(); ++g) {
        ASSERT_EQ(a[k].slices[q].grains[g].x, b[k].slices[q].grains[g].x) << what;
        ASSERT_EQ(a[k].slices[q].grains[g].v_norm, b[k].slices[q].grains[g].v_norm) << what;
      }
    }
    EXPECT_EQ(a[k].mu_eff_steady, b[k].mu_eff_steady) << what;
    EXPECT_EQ(a[k].mu_total_steady, b[k].mu_total_steady) << what;
    // Each angle's geometry (the plate rests elsewhere at each) comes back with the finished angles.
    EXPECT_EQ(a[k].floor_clearance_m, b[k].floor_clearance_m) << what;
    EXPECT_EQ(a[k].end_wall_clearance_m, b[k].end_wall_clearance_m) << what;
    EXPECT_EQ(a[k].metrics.mean_mu_eff, b[k].metrics.mean_mu_eff) << what;
  }
}

TEST(DemSweep, ASweepStoppedInAnyAngleResumesFromItsCheckpointBitIdentically) {
  core::ClearStopRequest();
  const PlateScenario sc =
      LoadPlateScenarioFile(std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/test/config/dem_tiny.yaml");
  DemPlateConfig config = MakeDemPlateConfig(sc);
  config.threads = 2;  // the thread blocks (state-dependent since they are balanced by cost) must come back too
  SweepOptions o;
  o.angles_deg = {90.0, 45.0};
  o.f_max_N = 60.0;
  o.t_end_s = 0.03;
  o.post_drive_s = 0.005;
  const std::vector<SweepTrial> whole = RunSweep(config, o);
  const std::string path = "/tmp/granular_hopper_sweep_" + std::to_string(::getpid()) + ".ckpt";
  // Stopped 40 % into the first angle, 60 % into the second, and early in the second (its first progress report).
  struct Stop {
    double angle, fraction;
  };
  for (const Stop stop : {Stop{90.0, 0.4}, Stop{45.0, 0.6}, Stop{45.0, 0.0}}) {
    const std::string what = "stopped at " + std::to_string(stop.fraction) + " of " + std::to_string(stop.angle);
    SweepOptions first = o;
    first.checkpoint = {path, 0.0, false};  // after every sample
    try {
      RunSweep(config, first, [&](double angle, double fraction, double) {
        if (angle == stop.angle && fraction >= stop.fraction) core::RequestStop();
      });
      ADD_FAILURE() << "the sweep was not " << what;
    } catch (const core::Interrupted&) {
    }
    core::ClearStopRequest();
    ASSERT_EQ(::access(path.c_str(), F_OK), 0) << "no checkpoint, " << what;
    SweepOptions again = o;
    again.checkpoint = {path, 0.0, true};
    ExpectSameTrials(RunSweep(config, again), whole, what);
    EXPECT_NE(::access(path.c_str(), F_OK), 0) << "the checkpoint outlived the sweep, " << what;
  }
  // A checkpoint of other options is refused, naming both.
  SweepOptions first = o;
  first.checkpoint = {path, 0.0, false};
  try {
    RunSweep(config, first, [&](double, double fraction, double) {
      if (fraction > 0.3) core::RequestStop();
    });
  } catch (const core::Interrupted&) {
  }
  core::ClearStopRequest();
  SweepOptions other = o;
  other.f_max_N = 70.0;
  other.checkpoint = {path, 0.0, true};
  const std::string e = gh_test::ErrorOf([&] { RunSweep(config, other); });
  EXPECT_NE(e.find("is of another sweep"), std::string::npos) << e;
  EXPECT_NE(e.find("fmax=70"), std::string::npos) << e;
  std::remove(path.c_str());
}

}  // namespace
}  // namespace granular_hopper::dem
