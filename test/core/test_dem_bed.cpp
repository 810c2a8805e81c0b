// Bed preparation, the DEM plate backend and the DEM scenario config.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <thread>
#include <tuple>

#include "../test_util.h"
#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/core/stop.h"
#include "granular_hopper/core/yaml_reader.h"
#include "granular_hopper/dem/bed.h"
#include "granular_hopper/dem/dem_plate.h"
#include "granular_hopper/dem/probes.h"
#include "granular_hopper/plate_scenario.h"

namespace granular_hopper::dem {
namespace {

const std::string kTinyConfig = std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/test/config/dem_tiny.yaml";

BedSpec SmallBed() {
  BedSpec s;
  s.grain.radius_m = 5e-3;
  s.box_size_m = Vec3(0.10, 0.06, 0.10);
  s.count = 300;
  s.settle_time_s = 0.3;
  return s;
}

TEST(DemBed, AContactLawsBadCoefficientIsReportedUnderItsKey) {
  // The laws name themselves (MindlinTangential friction); a bed spec names the key the value came from.
  auto error = [](auto&& change) {
    BedSpec s = SmallBed();
    change(s);
    try {
      s.Validate();
    } catch (const core::InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error([](BedSpec& s) { s.grain.wall_friction = 20.0; }).find("grain wall_friction: "), std::string::npos);
  EXPECT_NE(error([](BedSpec& s) { s.grain.friction = -1.0; }).find("grain friction: "), std::string::npos);
  EXPECT_NE(error([](BedSpec& s) { s.packing_friction = 11.0; }).find("bed packing_friction: "), std::string::npos);
  EXPECT_NE(error([](BedSpec& s) { s.grain.restitution = 0.0; }).find("grain restitution: "), std::string::npos);
}

TEST(DemBed, TheScheduleSettlesSoftStiffensGeometricallyAndRelaxesWithTheProductionLaws) {
  BedSpec s = SmallBed();
  s.stiffening_stages = 4;
  s.box_size_m.z() = 2.0;  // a grain falls 2 m in 0.639 s, longer than settle_time
  const std::vector<PreparationPhase> phases = PreparationSchedule(s);
  ASSERT_EQ(phases.size(), 6u);
  const PreparationPhase& settle = phases.front();
  EXPECT_EQ(settle.name, "settle");
  EXPECT_EQ(settle.laws.youngs_modulus_Pa, s.packing_youngs_modulus_Pa);
  EXPECT_EQ(settle.laws.rolling_friction, s.packing_rolling_friction);
  EXPECT_EQ(settle.laws.friction, s.packing_friction);
  EXPECT_EQ(settle.laws.wall_friction, s.grain.wall_friction);
  const double fall_s = std::sqrt(2.0 * 2.0 / s.gravity_mps2);
  EXPECT_NEAR(settle.steps * settle.dt_s, fall_s, settle.dt_s);
  EXPECT_EQ(settle.min_steps, settle.steps);
  EXPECT_EQ(settle.rest_ke_per_grain_J, s.rest_kinetic_energy_J);
  for (int k = 1; k <= 4; ++k) {
    const PreparationPhase& stage = phases[static_cast<std::size_t>(k)];
    EXPECT_EQ(stage.name, "stiffen " + std::to_string(k));
    // E0 (E1 / E0)^(k / 4): 1e7 Pa to 1e9 Pa in factors of 10^0.5; the Rayleigh step shrinks as E^-1/2.
    EXPECT_NEAR(stage.laws.youngs_modulus_Pa, 1e7 * std::pow(10.0, 0.5 * k), 1e-6 * stage.laws.youngs_modulus_Pa);
    EXPECT_NEAR(stage.dt_s / settle.dt_s, std::pow(10.0, -0.25 * k), 1e-9);
    EXPECT_EQ(stage.laws.rolling_friction, s.packing_rolling_friction);
    EXPECT_EQ(stage.rest_ke_per_grain_J, 0.0);  // every stage runs its whole time
  }
  const PreparationPhase& relax = phases.back();
  EXPECT_EQ(relax.name, "relax");
  EXPECT_EQ(relax.laws.youngs_modulus_Pa, s.grain.youngs_modulus_Pa);
  EXPECT_EQ(relax.laws.rolling_friction, s.grain.rolling_friction);
  EXPECT_EQ(relax.laws.friction, s.grain.friction);
  EXPECT_EQ(relax.min_steps, 0);
  EXPECT_EQ(relax.chunk_steps, std::max<std::int64_t>(100, relax.steps / 100));
  // The estimate counts the schedule's steps.
  double steps = 0.0;
  for (const PreparationPhase& p : phases) steps += static_cast<double>(p.steps);
  EXPECT_DOUBLE_EQ(EstimateBed(s).particle_steps, steps * static_cast<double>(s.count));
}

TEST(DemBed, ABedTooBigForTheBoxOrTheMachineIsRefusedBeforeAnythingIsAllocated) {
  // 10^9 grains: 8 GB of radii alone would be allocated before the old check; the estimate refuses at once.
  BedSpec s = SmallBed();
  s.count = 1000000000;
  const BedEstimate e = EstimateBed(s);
  EXPECT_DOUBLE_EQ(e.bytes, 1e12);
  EXPECT_GT(e.particle_steps, 1e9 * 1e3);
  try {
    RandomCloud(s);
    FAIL() << "a cloud of 10^9 grains in a 10 cm box was accepted";
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("need a cloud"), std::string::npos) << e.what();
  }
  // A box that holds them, but no machine here has 1 TB of memory available.
  s.box_size_m = Vec3(10.0, 10.0, 10.0);
  try {
    PrepareBed(s);
    FAIL() << "a 1 TB bed was accepted";
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("more memory than"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1000 GB"), std::string::npos) << e.what();
  }
  // The estimate of a real bed, as the preparation's first progress line says it.
  std::string first;
  PrepareBed(SmallBed(), [&](const std::string& phase, double, double) {
    if (first.empty()) first = phase;
  });
  EXPECT_EQ(first.rfind("estimate: 300 grains: about", 0), 0u) << first;
}

bool SameGrains(const Particles& a, const Particles& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a.x[i] != b.x[i] || a.v[i] != b.v[i] || a.w[i] != b.w[i] || a.radius[i] != b.radius[i]) return false;
  }
  return true;
}

TEST(DemBed, APreparationStoppedInAnyPhaseResumesFromItsCheckpointBitIdentically) {
  core::ClearStopRequest();
  BedSpec s = SmallBed();
  s.rest_kinetic_energy_J = 1e-30;  // every phase runs to its time limit: a relaxation long enough to stop in
  const Particles whole = PrepareBed(s);
  const std::string path = "/tmp/granular_hopper_bed_" + std::to_string(::getpid()) + ".ckpt";
  // Stopped a few chunks into the settling, into a stiffening stage and into the relaxation, each resumed.
  for (const std::string stop_in : {"settle", "stiffen 3", "relax"}) {
    Checkpointing ckpt{path, 0.0, false};  // a checkpoint after every chunk
    int chunks = 0;
    try {
      PrepareBed(
          s,
          [&](const std::string& phase, double, double) {
            if (phase == stop_in && ++chunks == 3) core::RequestStop();
          },
          nullptr, ckpt);
      ADD_FAILURE() << "the preparation was not stopped in " << stop_in;
    } catch (const core::Interrupted&) {
    }
    core::ClearStopRequest();
    ASSERT_EQ(::access(path.c_str(), F_OK), 0) << "no checkpoint after stopping in " << stop_in;
    std::vector<std::string> phases;
    ckpt.resume = true;
    const Particles resumed = PrepareBed(
        s, [&](const std::string& phase, double, double) { phases.push_back(phase); }, nullptr, ckpt);
    EXPECT_TRUE(SameGrains(resumed, whole)) << "stopped in " << stop_in;
    ASSERT_FALSE(phases.size() < 2);
    EXPECT_EQ(phases[1].rfind("resumed from", 0), 0u) << phases[1];
    EXPECT_NE(::access(path.c_str(), F_OK), 0) << "the checkpoint outlived the preparation";
  }
  // A checkpoint of another bed is refused, naming both.
  {
    Checkpointing ckpt{path, 0.0, false};
    try {
      PrepareBed(
          s,
          [&](const std::string& phase, double, double) {
            if (phase == "settle") core::RequestStop();
          },
          nullptr, ckpt);
    } catch (const core::Interrupted&) {
    }
    core::ClearStopRequest();
    BedSpec other = s;
    other.seed = 7;
    ckpt.resume = true;
    const std::string e = gh_test::ErrorOf([&] { PrepareBed(other, nullptr, nullptr, ckpt); });
    EXPECT_NE(e.find("is of another bed"), std::string::npos) << e;
    EXPECT_NE(e.find("seed=7"), std::string::npos) << e;
    std::remove(path.c_str());
  }
}

TEST(DemBed, AStopRequestEndsThePreparationWithinASecond) {
  // The request comes from another thread while the grains settle, at a moment the loop does not choose (as Ctrl-C's
  // handler would): the time from the request to the exception is the loop's polling latency.
  core::ClearStopRequest();
  BedSpec s = SmallBed();
  s.count = 3000;
  s.box_size_m = Vec3(0.20, 0.12, 0.20);
  std::atomic<bool> settling{false};
  std::chrono::steady_clock::time_point requested;
  std::thread stopper([&] {
    while (!settling) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    requested = std::chrono::steady_clock::now();
    core::RequestStop();
  });
  try {
    PrepareBed(s, [&](const std::string& phase, double, double) {
      if (phase == "settle") settling = true;
    });
    stopper.join();
    FAIL() << "the preparation ran on after a stop request";
  } catch (const core::Interrupted& e) {
    const auto caught = std::chrono::steady_clock::now();
    stopper.join();
    const double latency = std::chrono::duration<double>(caught - requested).count();
    EXPECT_NE(std::string(e.what()).find("bed preparation (settle) interrupted"), std::string::npos) << e.what();
    std::printf("[ measure  ] a stop request ended the preparation %.3f s after it was made\n", latency);
    EXPECT_LT(latency, 1.0);
  }
  core::ClearStopRequest();
}

// A value of the field's range other than v: an integer one more, a number 10 % less (or half way into the range).
template <typename Spec>
double OtherValue(const SpecField<Spec>& f, double v) {
  if (f.integer) return v + 1.0;
  const double w = v != 0.0 ? 0.9 * v : 0.5 * (f.range.lo + std::min(f.range.hi, 1.0));
  EXPECT_TRUE(f.range.Contains(w)) << f.key << " = " << w;
  return w;
}

TEST(DemSpec, EveryFieldIsInTheBedsCacheKeyAndRoundTripsThroughTheConfig) {
  const PlateScenario sc = LoadPlateScenarioFile(kTinyConfig);
  const BedSpec base = MakeDemPlateConfig(sc).bed;
  int fields = 0;
  // Each field of a list, changed in a copy of the scenario (spec_of picks the grain's or the bed's spec).
  auto check = [&](const auto& list, const char* section, auto spec_of) {
    for (const auto& f : list) {
      const double w = OtherValue(f, f.get(spec_of(sc)));
      PlateScenario changed = sc;
      f.set(spec_of(changed), w);
      // A bed made with another value is another bed: a field left out of the key would reuse a stale one.
      EXPECT_NE(MakeDemPlateConfig(changed).bed.CacheKey(), base.CacheKey()) << section << " " << f.key;
      PlateScenario back = LoadPlateScenario(ToYaml(changed), "round trip");
      EXPECT_EQ(f.get(spec_of(back)), w) << section << " " << f.key;
      ++fields;
    }
  };
  check(
      GrainSpecFields(), "grain", [](auto& s) -> auto& { return s.dem.grain; });
  check(
      BedSpecFields(), "bed", [](auto& s) -> auto& { return s.dem.bed; });
  EXPECT_EQ(fields, 24);
  // A value out of a field's range is refused under its key path when the config is read.
  YAML::Node root = ToYaml(sc);
  root["dem"]["grain"]["density"] = 1e5;
  try {
    LoadPlateScenario(root, "test");
    FAIL() << "a density of 1e5 kg/m^3 was accepted";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("dem.grain.density"), std::string::npos) << e.what();
  }
}

TEST(DemBed, RandomCloudHasNoOverlapAndStaysInTheBox) {
  const BedSpec s = SmallBed();
  const Particles p = RandomCloud(s);
  ASSERT_EQ(p.size(), 300u);
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_GE(p.x[i].minCoeff() - p.radius[i], -1e-12);
    EXPECT_LE(p.x[i].x() + p.radius[i], s.box_size_m.x() + 1e-12);
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      EXPECT_GE((p.x[i] - p.x[j]).norm(), p.radius[i] + p.radius[j]) << i << " " << j;
    }
  }
  BedSpec crowded = s;
  crowded.count = 5000;
  EXPECT_THROW(RandomCloud(crowded), core::InvalidArgument);  // cannot fit: the message says how to fix it
}

// Near the jamming limit random addition finds no hole for some of the last grains (the 9e5-grain paper bed hit
// this at 0.33): they go into a layer on top instead of failing the preparation.
TEST(DemBed, RandomCloudPutsGrainsThatFindNoHoleInALayerOnTop) {
  BedSpec s = SmallBed();
  s.grain.radius_m = 1e-3;
  s.box_size_m = Vec3(0.04, 0.04, 0.06);
  s.count = 10000;
  s.cloud_solid_fraction = 0.36;  // the most the spec allows
  const Particles p = RandomCloud(s);
  ASSERT_EQ(p.size(), 10000u);
  const double r = s.grain.radius_m;
  const double area = (s.box_size_m.x() - 2 * r) * (s.box_size_m.y() - 2 * r);
  const double nominal_top = 10000 * 4.0 / 3.0 * M_PI * r * r * r / (s.cloud_solid_fraction * area) + 2 * r;
  int above = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    above += p.x[i].z() + p.radius[i] > nominal_top + 1e-12;
    EXPECT_GE(p.x[i].minCoeff() - p.radius[i], -1e-12);
    EXPECT_LE(p.x[i].x() + p.radius[i], s.box_size_m.x() + 1e-12);
    EXPECT_LE(p.x[i].y() + p.radius[i], s.box_size_m.y() + 1e-12);
    EXPECT_LE(p.x[i].z() + p.radius[i], 1.9 * s.box_size_m.z());
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      EXPECT_GE((p.x[i] - p.x[j]).norm(), p.radius[i] + p.radius[j]) << i << " " << j;
    }
  }
  std::printf("[ measure  ] %d of 10000 grains found no hole below %.4f m and went into the top layer\n", above,
              nominal_top);
  EXPECT_GT(above, 0);  // the case exercises the layer
}

TEST(DemBed, PreparedBedIsAtRestAndCachedByItsSpec) {
  const BedSpec s = SmallBed();
  const std::string dir = "/tmp/granular_hopper_bed_cache_" + std::to_string(::getpid());
  BedStats first_stats, second_stats;
  bool cached = true;
  const Particles first = PrepareBedCached(s, dir, nullptr, &first_stats, &cached);
  EXPECT_FALSE(cached);
  const Particles second = PrepareBedCached(s, dir, nullptr, &second_stats, &cached);
  EXPECT_TRUE(cached);
  EXPECT_EQ(first.x, second.x);
  EXPECT_EQ(first.radius, second.radius);
  for (const Vec3& v : second.v) EXPECT_EQ(v, Vec3::Zero());
  // Every grain sits in the lower part of the box.
  for (std::size_t i = 0; i < first.size(); ++i) EXPECT_LT(first.x[i].z(), 0.08);
  BedSpec other = s;
  other.seed = 2;
  EXPECT_NE(other.CacheKey(), s.CacheKey());
  other = s;
  other.grain.rolling_friction = 0.2;
  EXPECT_NE(other.CacheKey(), s.CacheKey());
  std::system(("rm -rf " + dir).c_str());
}

TEST(DemBed, LooseBedReachesThePapersPorosity) {
  // The dem_quick recipe (mu_r 1.0 and friction 0.55 while packing) on a smaller bed of the same grains.
  BedSpec s;
  s.grain.radius_m = 3e-3;
  s.box_size_m = Vec3(0.18, 0.12, 0.15);
  s.count = 8000;
  s.packing_friction = 0.55;
  s.threads = 2;
  BedStats stats;
  PrepareBed(s, nullptr, &stats);
  std::printf("[ measure  ] prepared bed: porosity %.4f over %lld core grains, surface at %.4f m\n", stats.porosity,
              static_cast<long long>(stats.core_grains), stats.surface_z_m);
  EXPECT_GT(stats.core_grains, 1000);
  EXPECT_NEAR(stats.porosity, 0.46, 0.01);
}

TEST(DemScenario, ConfigsLoadRoundTripAndRefuseAnUnstableStep) {
  for (const std::string name :
       {"/config/dem_quick.yaml", "/config/dem_deep.yaml", "/config/dem_paper.yaml", "/test/config/dem_tiny.yaml"}) {
    const PlateScenario sc = LoadPlateScenarioFile(std::string(GRANULAR_HOPPER_SOURCE_DIR) + name);
    EXPECT_EQ(sc.backend, "dem") << name;
    const std::string text = core::EmitYaml(ToYaml(sc));
    EXPECT_EQ(core::EmitYaml(ToYaml(LoadPlateScenario(core::ParseYaml(text, "rt"), "rt"))), text) << name;
  }
  const PlateScenario quick = LoadPlateScenarioFile(std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/config/dem_quick.yaml");
  const DemPlateConfig c = MakeDemPlateConfig(quick);
  EXPECT_NEAR(c.TimeStep(), 0.19 * 2.0 * c.MaxTimeStep(), 1e-18);
  EXPECT_NEAR(c.TimeStep(), 4.94e-6, 0.05e-6);  // 0.19 of the 2.6e-5 s Rayleigh step of 3 mm grains
  YAML::Node y = ToYaml(quick);
  y["simulation"]["dt"] = "1e-4";
  try {
    LoadPlateScenario(y, "'quick'");
    FAIL() << "accepted dt above the critical step";
  } catch (const core::ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("dt = 0.0001 s"), std::string::npos) << m;
    EXPECT_NE(m.find("Rayleigh critical step"), std::string::npos) << m;
  }
  y = ToYaml(quick);
  y["dem"]["bed"]["count"] = "2.5";
  EXPECT_THROW(LoadPlateScenario(y, "q"), core::ConfigError);
  y = ToYaml(quick);
  y["dem"]["grain"]["frction"] = "0.4";
  EXPECT_THROW(LoadPlateScenario(y, "q"), core::ConfigError);
}

// The tiny bed under a scaled-down kick at 60 degrees.
struct TinyTrial {
  std::vector<double> s_axis;
  core::HopMetrics final;
  core::PlateState mid;
  double first_added_mass_kg = 0.0, peak_added_mass_in_drive_kg = 0.0, final_added_mass_kg = 0.0;
  double final_speed_mps = 0.0, peak_speed_mps = 0.0;
};

TinyTrial RunTiny(DemPlate& plate) {
  core::PlateTrial trial(plate, core::KickoffProfile::HalfSine(60.0, 0.05, core::DegToRad(60.0)), 0.01);
  TinyTrial out;
  out.first_added_mass_kg = trial.State().added_mass_kg;
  while (!trial.Done()) {
    trial.Step();
    const core::PlateState& st = trial.State();
    out.s_axis.push_back(st.s_axis_m);
    if (out.mid.t_s == 0.0 && st.t_s >= 0.025) out.mid = st;
    if (st.t_s <= 0.05) out.peak_added_mass_in_drive_kg = std::max(out.peak_added_mass_in_drive_kg, st.added_mass_kg);
    out.peak_speed_mps = std::max(out.peak_speed_mps, st.v_WPo_mps.norm());
  }
  out.final = trial.Metrics();
  out.final_added_mass_kg = trial.State().added_mass_kg;
  out.final_speed_mps = trial.State().v_WPo_mps.norm();
  return out;
}

TEST(DemPlateBackend, KickIntoATinyBedGivesConsistentForcesAndIsDeterministic) {
  const PlateScenario sc = LoadPlateScenarioFile(kTinyConfig);
  DemPlate plate(MakeDemPlateConfig(sc));
  EXPECT_NEAR(plate.State().p_WPo_m.norm(), 0.0, 1e-12);  // the rested plate is the origin
  const TinyTrial a = RunTiny(plate);
  const TinyTrial b = RunTiny(plate);
  EXPECT_EQ(a.s_axis, b.s_axis);  // Reset restores the same bed: bit-identical
  const core::PlateState& s = a.mid;
  std::printf(
      "[ measure  ] tiny DEM kick at 60 deg: s(0.025 s) %.4f m, v %.3f m/s, N_bottom %.2f N, F_fric %.2f N, "
      "front %.2f N, final travel %.4f m, mean mu %.3f, added mass %.4f kg\n",
      s.s_axis_m, s.v_axis_mps, s.n_bottom_N, s.f_friction_N, s.face(core::PlateFace::kFront).normal_W.norm(),
      a.final.axis_travel_m, a.final.mean_mu_eff, s.added_mass_kg);
  EXPECT_GT(a.final.axis_travel_m, 0.005);
  EXPECT_GT(s.n_bottom_N, 1.0);
  // mu_eff is F_friction / N_bottom, which the Coulomb law at each grain bounds by the plate friction 0.5.
  EXPECT_GT(a.final.mean_mu_eff, 0.0);
  EXPECT_LT(a.final.mean_mu_eff, 0.5 + 1e-9);
  // The per-face loads add up to the total force on the plate.
  Vec3 sum = Vec3::Zero();
  for (const auto& f : s.faces) sum += f.normal_W + f.tangential_W;
  EXPECT_NEAR((sum - s.F_Po_W_N).norm(), 0.0, 1e-9 * (1.0 + s.F_Po_W_N.norm()));
  // Bottom normal points up (the bed pushes the plate up), its tangential part lies in the face.
  EXPECT_GT(s.face(core::PlateFace::kBottom).normal_W.z(), 0.0);
  EXPECT_NEAR(s.face(core::PlateFace::kBottom).tangential_W.z(), 0.0, 1e-12);
  EXPECT_GE(s.added_mass_kg, 0.0);
  // Eq. 2 with its floor speed: defined before the plate moves (no grain moves with it) and bounded as it stops,
  // where the bare ratio counts every slow grain.
  std::printf(
      "[ measure  ] tiny DEM kick: added mass %.4f kg at the start, peak %.4f kg in the drive, %.4f kg at "
      "the end (plate at %.3f of its peak speed)\n",
      a.first_added_mass_kg, a.peak_added_mass_in_drive_kg, a.final_added_mass_kg,
      a.final_speed_mps / a.peak_speed_mps);
  EXPECT_EQ(a.first_added_mass_kg, 0.0);
  EXPECT_TRUE(std::isfinite(a.final_added_mass_kg));
  EXPECT_LE(a.final_added_mass_kg, a.peak_added_mass_in_drive_kg);
}

TEST(DemProbes, NormalizedVelocityIsEquationTwoAboveTheFloorAndBoundedBelowIt) {
  const Vec3 grain(0.3, 0.0, -0.4);
  EXPECT_NEAR(NormalizeVelocity(grain, Vec3(1.0, 0.0, 0.0), 0.05).v_norm, 0.3, 1e-15);  // eq. 2
  EXPECT_NEAR(NormalizeVelocity(grain, Vec3(0.0, 0.0, -2.0), 0.05).v_norm, 0.2, 1e-15);
  const NormalizedVelocity slow = NormalizeVelocity(grain, Vec3(0.0, 0.0, -0.01), 0.05);
  EXPECT_NEAR(slow.v_norm, 0.01 * 0.4 / (0.05 * 0.05), 1e-12);  // over the floor, not 4e3 / 1e-4
  EXPECT_NEAR(slow.v_norm, slow.horizontal + slow.vertical, 1e-15);
  EXPECT_EQ(NormalizeVelocity(grain, Vec3::Zero(), 0.05).v_norm, 0.0);
  EXPECT_TRUE(std::isnan(NormalizeVelocity(grain, Vec3::Zero(), 0.0).v_norm));
  EXPECT_EQ(VNormFloor(0.0), 1e-3);
  EXPECT_NEAR(VNormFloor(2.0), 0.5, 1e-15);
}

TEST(DemPlateBackend, ResetsAfterTheFirstStartFromTheSameRestedBed) {
  // The rest is done once and copied: a trial after a trial at another angle equals one on a fresh backend.
  const PlateScenario sc = LoadPlateScenarioFile(kTinyConfig);
  DemPlate reused(MakeDemPlateConfig(sc));
  core::PlateTrial other(reused, core::KickoffProfile::HalfSine(60.0, 0.05, core::DegToRad(30.0)), 0.0);
  while (!other.Done()) other.Step();
  const TinyTrial after = RunTiny(reused);
  DemPlate fresh(MakeDemPlateConfig(sc));
  const TinyTrial first = RunTiny(fresh);
  EXPECT_EQ(after.s_axis, first.s_axis);
  EXPECT_EQ(reused.origin(), fresh.origin());
}

TEST(DemBed, SpatialSortIsAPermutationThatKeepsNeighboursClose) {
  Particles p = RandomCloud(SmallBed());
  Particles sorted = p;
  SortSpatially(sorted, 4.0 * SmallBed().grain.radius_m);
  ASSERT_EQ(sorted.size(), p.size());
  // Same grains (position and mass together), in another order.
  auto key = [](const Particles& q, std::size_t i) {
    return std::make_tuple(q.x[i].x(), q.x[i].y(), q.x[i].z(), q.mass[i]);
  };
  std::vector<std::tuple<double, double, double, double>> a, b;
  for (std::size_t i = 0; i < p.size(); ++i) {
    a.push_back(key(p, i));
    b.push_back(key(sorted, i));
  }
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  EXPECT_EQ(a, b);
  // Consecutive grains are closer in space than in the shuffled order.
  auto mean_step = [](const Particles& q) {
    double sum = 0.0;
    for (std::size_t i = 1; i < q.size(); ++i) sum += (q.x[i] - q.x[i - 1]).norm();
    return sum / static_cast<double>(q.size() - 1);
  };
  Particles shuffled = p;
  std::mt19937 rng(7);
  std::shuffle(shuffled.x.begin(), shuffled.x.end(), rng);
  EXPECT_LT(mean_step(sorted), 0.5 * mean_step(shuffled));
  const std::string e = [&] {
    try {
      SortSpatially(sorted, 0.0);
    } catch (const std::exception& ex) {
      return std::string(ex.what());
    }
    return std::string();
  }();
  EXPECT_NE(e.find("spatial sort cell size = 0 m"), std::string::npos) << e;
}

}  // namespace
}  // namespace granular_hopper::dem
