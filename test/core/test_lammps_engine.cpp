// LAMMPS as the DEM engine: the deck carries every grain field, and a sweep of the tiny bed run in LAMMPS on 1 and 2
// MPI ranks gives the built-in engine's depth, speed and friction within the tolerances below. Needs Debian's lammps
// and openmpi-bin (scripts/setup installs them).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>

#include "../test_util.h"
#include "granular_hopper/dem/lammps_engine.h"
#include "granular_hopper/plate_scenario.h"

namespace granular_hopper::dem {
namespace {

DemPlateConfig TinyConfig() {
  return MakeDemPlateConfig(
      LoadPlateScenarioFile(std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/test/config/dem_tiny.yaml"));
}

std::string TempDir(const std::string& name) {
  const std::string dir = "/tmp/granular_hopper_" + name + "_" + std::to_string(::getpid());
  EXPECT_EQ(std::system(("rm -rf '" + dir + "' && mkdir -p '" + dir + "'").c_str()), 0);
  return dir;
}

// The tiny bed, prepared once for the suite, with the plate rested at 90 deg.
DemPlate& TinyPlate() {
  static std::unique_ptr<DemPlate> plate = [] {
    auto p = std::make_unique<DemPlate>(TinyConfig());
    p->Reset(core::DegToRad(90.0));
    return p;
  }();
  return *plate;
}

TEST(LammpsEngine, EveryGrainFieldHasAPlaceInTheRunAndEachCoefficientReachesTheDeck) {
  const auto& fields = GrainSpecFields();
  const auto& use = LammpsGrainFieldUse();
  ASSERT_EQ(use.size(), fields.size()) << "a grain field without a LAMMPS use (or a use without a field)";
  const DemPlate& plate = TinyPlate();
  LammpsTrialDeck d;
  d.steps = 100;
  const std::string dir = TempDir("lammps_deck");
  WriteLammpsTrial(plate.config(), plate.world(), d, dir);
  const std::string base = gh_test::Slurp(dir + "/trial.in");
  for (std::size_t i = 0; i < fields.size(); ++i) {
    EXPECT_STREQ(use[i].first, fields[i].key);
    // Radius, spread and density reach LAMMPS through the prepared grains (the bed's cache key holds them); every
    // law coefficient must change the deck.
    if (std::string(use[i].second).rfind("data file", 0) == 0) continue;
    DemPlateConfig changed = plate.config();
    const double v = fields[i].get(changed.bed.grain);
    fields[i].set(changed.bed.grain, v > 0.0 ? 0.9 * v : 0.1);
    WriteLammpsTrial(changed, plate.world(), d, dir);
    EXPECT_NE(gh_test::Slurp(dir + "/trial.in"), base) << fields[i].key << " does not reach the LAMMPS deck";
  }
  // The data file: every grain and the plate's proxy, with the velocities the rested world has.
  const std::string data = gh_test::Slurp(dir + "/bed.data");
  EXPECT_NE(data.find(std::to_string(plate.world().particles().size() + 1) + " atoms"), std::string::npos);
  EXPECT_NE(data.find("Velocities"), std::string::npos);
  std::system(("rm -rf '" + dir + "'").c_str());
}

TEST(LammpsEngine, CommandFillsTheRanksIntoTheLauncher) {
  LammpsOptions o;
  o.ranks = 3;
  o.mpirun = "srun -n {ranks} --exclusive";
  EXPECT_EQ(LammpsCommand(o, "trial.in", "log.lammps"),
            "srun -n 3 --exclusive lmp -nocite -in 'trial.in' -log 'log.lammps'");
  o.ranks = 0;
  EXPECT_THROW(LammpsCommand(o, "trial.in", "log"), core::InvalidArgument);
}

// What the comparison allows: the same bed, laws and drive, but LAMMPS starts without the tangential springs the
// rested contacts hold, sums forces in another order (and across ranks), and its wall is of infinite mass; on ~800
// grains of 5 mm those differences grow over a trial.
constexpr double kDepthTolerance = 0.10;  // relative: depth at the drive's end, peak speed, added mass
constexpr double kMuTolerance = 0.06;     // absolute, steady mu_eff

TEST(LammpsEngine, ATinySweepOnOneAndTwoRanksAgreesWithTheBuiltInEngine) {
  ASSERT_EQ(std::system("command -v lmp >/dev/null && command -v mpirun >/dev/null"), 0)
      << "lmp or mpirun not found: scripts/setup installs Debian's lammps and openmpi-bin";
  SweepOptions o;
  o.angles_deg = {90.0, 45.0};
  o.f_max_N = 60.0;
  o.t_end_s = 0.03;
  o.post_drive_s = 0.005;
  const DemPlateConfig config = TinyConfig();
  const std::vector<SweepTrial> ours = RunSweep(config, o);
  for (int ranks : {1, 2}) {
    LammpsOptions l;
    l.ranks = ranks;
    l.work_dir = TempDir("lammps_sweep_" + std::to_string(ranks));
    const std::vector<SweepTrial> theirs = RunLammpsSweep(config, o, l);
    ASSERT_EQ(theirs.size(), ours.size());
    for (std::size_t k = 0; k < ours.size(); ++k) {
      const SweepTrial &a = ours[k], &b = theirs[k];
      std::printf(
          "[ measure  ] %g deg, %d rank(s): depth %.3f / %.3f mm, peak speed %.4f / %.4f m/s, mu_eff %.4f / %.4f, "
          "added mass %.4f / %.4f kg (built-in / LAMMPS)\n",
          a.angle_deg, ranks, 1e3 * a.final_depth_m, 1e3 * b.final_depth_m, a.peak_speed_mps, b.peak_speed_mps,
          a.mu_eff_steady, b.mu_eff_steady, a.added_mass_kg, b.added_mass_kg);
      EXPECT_EQ(b.angle_deg, a.angle_deg);
      EXPECT_NEAR(b.final_depth_m, a.final_depth_m, kDepthTolerance * a.final_depth_m);
      EXPECT_NEAR(b.peak_speed_mps, a.peak_speed_mps, kDepthTolerance * a.peak_speed_mps);
      EXPECT_NEAR(b.mu_eff_steady, a.mu_eff_steady, kMuTolerance);
      EXPECT_EQ(b.slices.size(), a.slices.size());
      EXPECT_NEAR(b.added_mass_kg, a.added_mass_kg, kDepthTolerance * a.added_mass_kg);
      EXPECT_NEAR(b.mu_total_steady, a.mu_total_steady, kMuTolerance);
      // Both engines measure the clearances against the same box from the same rested plate, so they differ by no
      // more than the depths do.
      ASSERT_TRUE(std::isfinite(b.floor_clearance_m) && std::isfinite(b.end_wall_clearance_m));
      EXPECT_NEAR(b.floor_clearance_m, a.floor_clearance_m, kDepthTolerance * a.final_depth_m);
      EXPECT_NEAR(b.end_wall_clearance_m, a.end_wall_clearance_m, kDepthTolerance * a.final_depth_m);
    }
    // The same outputs as the built-in engine's.
    const std::string out = TempDir("lammps_out_" + std::to_string(ranks));
    WriteSweep(theirs, out, "test (LAMMPS)");
    const std::string table = gh_test::Slurp(out + "/sweep.csv");
    EXPECT_EQ(std::count(table.begin(), table.end(), '\n'), 3);
    EXPECT_NE(gh_test::Slurp(out + "/friction_table.yaml").find("mu: ["), std::string::npos);
    EXPECT_NE(gh_test::Slurp(out + "/trial_45.csv").find("t,F_drive,s_axis,v_axis"), std::string::npos);
    EXPECT_NE(gh_test::Slurp(out + "/field_45_t15ms.csv").find("x,z,radius,v_norm"), std::string::npos);
    std::system(("rm -rf '" + out + "' '" + l.work_dir + "'").c_str());
  }
}

// The deck and the cloud without comment lines: a field that only reached a comment would not reach LAMMPS.
std::string WithoutComments(const std::string& text) {
  std::istringstream in(text);
  std::string out;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] != '#') out += line + "\n";
  }
  return out;
}

TEST(LammpsEngine, EveryBedAndGrainFieldReachesThePreparationDeckOrItsCloud) {
  BedSpec base = TinyConfig().bed;
  base.count = 200;
  const std::string dir = TempDir("lammps_prep_deck");
  auto written = [&](const BedSpec& spec) {
    WriteLammpsPreparation(spec, dir);
    return gh_test::Slurp(dir + "/prepare.in") + gh_test::Slurp(dir + "/cloud.data");
  };
  const std::string before = written(base);
  // Every phase of the schedule is in the deck, in order, with its own laws (grain-grain and walls), step and rest
  // check: a deck that swapped the packing and production laws fails here.
  const std::vector<PreparationPhase> schedule = PreparationSchedule(base);
  std::size_t at = 0;
  for (std::size_t k = 0; k < schedule.size(); ++k) {
    const PreparationPhase& phase = schedule[k];
    at = before.find("\n# " + phase.name + ":", at);
    ASSERT_NE(at, std::string::npos) << "phase '" << phase.name << "' is not in the deck (or out of order)";
    const std::size_t end = before.find("\n# ", at + 1);
    const std::string section = before.substr(at, end == std::string::npos ? std::string::npos : end - at);
    std::ostringstream dt;
    dt.precision(12);
    dt << "timestep " << phase.dt_s << "\n";
    EXPECT_NE(section.find("pair_coeff 1 1 " + LammpsGranularModel(phase.laws, phase.laws.friction) + "\n"),
              std::string::npos)
        << phase.name;
    EXPECT_NE(section.find("wall/gran granular " + LammpsGranularModel(phase.laws, phase.laws.wall_friction)),
              std::string::npos)
        << phase.name;
    EXPECT_NE(section.find(dt.str()), std::string::npos) << phase.name;
    EXPECT_EQ(section.find("then \"jump SELF rested") != std::string::npos, phase.rest_ke_per_grain_J > 0.0)
        << phase.name << ": a rest check where the schedule has none, or none where it has one";
  }
  auto changes_deck = [&](const char* key, bool integer, double v, auto set) {
    BedSpec changed = base;
    set(changed, integer ? v + 1.0 : (v > 0.0 ? 0.9 * v : 0.1));
    EXPECT_NE(WithoutComments(written(changed)), WithoutComments(before)) << key << " does not reach LAMMPS";
  };
  for (const SpecField<BedSpec>& f : BedSpecFields())
    changes_deck(f.key, f.integer, f.get(base), [&](BedSpec& s, double v) { f.set(s, v); });
  for (const SpecField<GrainSpec>& f : GrainSpecFields())
    changes_deck(f.key, f.integer, f.get(base.grain), [&](BedSpec& s, double v) { f.set(s.grain, v); });
  std::system(("rm -rf '" + dir + "'").c_str());
}

// A bed is a random packing: LAMMPS integrates and sums in another order, so its bed is another sample of the same
// recipe, not the same grains. What two samples of 800 grains of 5 mm (a bed too small for a porosity core) share:
// the surface height and the mean height of the grains' centres, within the tolerance below (measured: 0.05 radius
// between the engines on 1 and 2 ranks, 0.09 radius between built-in beds of seeds 1-4). An intrusion into a bed this
// small varies more from one seed to the next (seeds 1-4: 5.4-10.2 mm at 90 deg) than between the engines, so it is
// compared on the 40k bed (docs/dem.md).
constexpr double kHeightTolerance = 0.2;  // grain radii: surface height, mean centre height
// Until the grains land they fall under gravity and the packing drag alone: the kinetic energy per grain at each of
// the first chunks of the settling is the same in both engines but for the integrators' error (measured: 0.07 %).
constexpr int kFreeFallChunks = 4;
constexpr double kFreeFallTolerance = 0.01;  // relative

double MeanHeight(const Particles& p) {
  double z = 0.0;
  for (const Vec3& x : p.x) z += x.z();
  return z / static_cast<double>(p.size());
}

TEST(LammpsEngine, ABedPreparedInLammpsOnOneAndTwoRanksMatchesTheBuiltInOneAndIsCachedUnderItsOwnKey) {
  ASSERT_EQ(std::system("command -v lmp >/dev/null && command -v mpirun >/dev/null"), 0)
      << "lmp or mpirun not found: scripts/setup installs Debian's lammps and openmpi-bin";
  DemPlateConfig config = TinyConfig();
  config.cache_dir = TempDir("lammps_bed_cache");
  // The kinetic energy per grain after each chunk of the settling, as the progress reports it.
  auto settling = [](std::vector<double>* ke) {
    return [ke](const std::string& phase, double, double ke_per_grain) {
      if (phase == "settle") ke->push_back(ke_per_grain);
    };
  };
  std::vector<double> ours;
  const DemPlate builtin(config, settling(&ours));
  EXPECT_FALSE(builtin.bed_from_cache());
  ASSERT_GE(ours.size(), static_cast<std::size_t>(kFreeFallChunks));
  const double r = config.bed.grain.radius_m;
  const Vec3 box = config.bed.box_size_m;
  for (int ranks : {1, 2}) {
    LammpsOptions l;
    l.ranks = ranks;
    l.work_dir = TempDir("lammps_bed_" + std::to_string(ranks));
    DemPlateConfig on_lammps = config;
    on_lammps.bed_engine = LammpsBedEngine(l);
    std::vector<std::string> phases;
    std::vector<double> theirs;
    const DemPlate plate(on_lammps, [&](const std::string& phase, double fraction, double ke) {
      if (phases.empty() || phases.back() != phase) phases.push_back(phase);
      settling (&theirs)(phase, fraction, ke);
    });
    ASSERT_GE(theirs.size(), static_cast<std::size_t>(kFreeFallChunks));
    for (int c = 0; c < kFreeFallChunks; ++c) {
      std::printf("[ measure  ] %d rank(s), settling chunk %d: kinetic energy %.6g / %.6g J per grain\n", ranks, c + 1,
                  ours[c], theirs[c]);
      EXPECT_NEAR(theirs[c], ours[c], kFreeFallTolerance * ours[c]) << "kinetic energy after settling chunk " << c + 1;
    }
    EXPECT_FALSE(plate.bed_from_cache()) << "a bed of another engine was read from the cache";
    // The progress named every phase of the schedule, after the estimate.
    const std::vector<PreparationPhase> schedule = PreparationSchedule(config.bed);
    ASSERT_EQ(phases.size(), schedule.size() + 1);
    for (std::size_t k = 0; k < schedule.size(); ++k) EXPECT_EQ(phases[k + 1], schedule[k].name);
    const BedStats &a = builtin.bed_stats(), &b = plate.bed_stats();
    const double za = MeanHeight(builtin.world().particles()), zb = MeanHeight(plate.world().particles());
    std::printf(
        "[ measure  ] bed on %d rank(s): surface %.2f / %.2f mm, mean centre height %.2f / %.2f mm (built-in / "
        "LAMMPS)\n",
        ranks, 1e3 * a.surface_z_m, 1e3 * b.surface_z_m, 1e3 * za, 1e3 * zb);
    EXPECT_NEAR(b.surface_z_m, a.surface_z_m, kHeightTolerance * r);
    EXPECT_NEAR(zb, za, kHeightTolerance * r);
    // Every grain in the container, and the bed the cloud's grains.
    const Particles& p = plate.world().particles();
    ASSERT_EQ(p.size(), static_cast<std::size_t>(config.bed.count));
    for (std::size_t i = 0; i < p.size(); ++i) {
      for (int ax = 0; ax < 2; ++ax) {
        EXPECT_GT(p.x[i][ax], 0.9 * r) << "grain " << i;
        EXPECT_LT(p.x[i][ax], box[ax] - 0.9 * r) << "grain " << i;
      }
      EXPECT_GT(p.x[i].z(), 0.9 * r) << "grain " << i;
    }
    // The second time, the cache holds it (under the engine's key, not the built-in bed's).
    const DemPlate again(on_lammps);
    EXPECT_TRUE(again.bed_from_cache());
    EXPECT_EQ(again.world().particles().x, p.x);
    std::system(("rm -rf '" + l.work_dir + "'").c_str());
  }
  std::system(("rm -rf '" + config.cache_dir + "'").c_str());
}

}  // namespace
}  // namespace granular_hopper::dem
