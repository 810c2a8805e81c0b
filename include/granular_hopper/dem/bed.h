// Preparing a loose granular bed (paper §II.A): pour, settle with high rolling resistance so the packing stays
// loose, stiffen to the production modulus, reset the rolling resistance, relax; then measure the porosity.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/dem/dem_world.h"

namespace granular_hopper::dem {

struct GrainSpec {
  double radius_m = 1e-3;
  double radius_spread = 0.0;  // radii uniform in [r (1 - spread), r (1 + spread)]
  double density_kg_m3 = 2500.0;
  double youngs_modulus_Pa = 1e9;
  double poisson_ratio = 0.3;
  double restitution = 0.5;
  double friction = 0.45;       // grain-grain
  double wall_friction = 0.45;  // grain-container wall
  double rolling_friction = 0.15;
  double rolling_stiffness_N_per_m = 5000.0;
  double rolling_damping_Ns_per_m = 1.0;
  void Validate() const;
};

struct BedSpec {
  GrainSpec grain;
  Vec3 box_size_m = Vec3(0.30, 0.15, 0.20);  // container (x, y, z); the bed fills it from the floor
  std::int64_t count = 10000;
  std::uint32_t seed = 1;
  double cloud_solid_fraction = 0.33;  // random non-overlapping cloud the grains fall from
  // Preparation: a softer modulus and high rolling resistance while settling, as the paper does for a loose bed.
  double packing_youngs_modulus_Pa = 1e7;
  double packing_rolling_friction = 1.0;
  double packing_friction = 0.45;       // grain-grain sliding friction while settling
  double packing_drag_per_s = 2.0;      // light viscous drag while settling [1/s]
  int stiffening_stages = 8;            // geometric ramp from the packing to the production modulus
  double time_step_fraction = 0.2;      // dt = fraction x Rayleigh step of the current modulus
  double settle_time_s = 0.6;           // soft settling, at most
  double stage_time_s = 0.01;           // per stiffening stage
  double rest_kinetic_energy_J = 1e-8;  // per grain: "settled"
  double final_relax_time_s = 0.05;     // at most, after the rolling resistance is reset
  int threads = 1;
  double gravity_mps2 = 9.81;
  void Validate() const;
  /// Stable text of every field: the cache key of the prepared bed.
  std::string CacheKey() const;
};

/// One scalar of a spec (GrainSpec or BedSpec), written once: its YAML key (under dem.grain or dem.bed), unit,
/// range, whether it is an integer, and its token in the bed's cache key. Reading (the key named in every range
/// error), writing, validation and the cache key all iterate these lists, so a field cannot be read and then left
/// out of the cache key (which would silently reuse a bed made without it).
template <typename Spec>
struct SpecField {
  const char* key;
  const char* unit;
  core::Interval range;
  bool integer;
  const char* cache_token;
  double (*get)(const Spec&);
  void (*set)(Spec&, double);
};
/// In cache-key order. The box (three numbers), the thread count and gravity are the bed's too, outside the lists.
const std::vector<SpecField<GrainSpec>>& GrainSpecFields();
const std::vector<SpecField<BedSpec>>& BedSpecFields();

/// Random grain positions without overlap, filling the container from the floor at cloud_solid_fraction.
Particles RandomCloud(const BedSpec& spec);

/// Contact laws of the spec at a given modulus and rolling friction (grain-grain, grain-wall).
ContactModel GrainGrainModel(const GrainSpec& g, double youngs_modulus_Pa, double rolling_friction);
ContactModel GrainWallModel(const GrainSpec& g, double youngs_modulus_Pa, double rolling_friction);
Container BedContainer(const BedSpec& spec);

struct BedStats {
  double porosity = 0.0;     // 1 - solid fraction in the core region
  double surface_z_m = 0.0;  // mean height of the top of the bed
  double core_volume_m3 = 0.0;
  std::int64_t core_grains = 0;
};

/// Porosity counted by centres in a core region at least 2 diameters from the walls and floor and 3 below
/// the surface (the surface: mean of the highest grain tops in columns one diameter wide).
BedStats MeasureBed(const Particles& p, const Container& box);

/// One phase of the preparation recipe as every engine runs it (the built-in one and LAMMPS iterate the same list):
/// the laws (grain-grain, and grain-wall with the wall friction), the step, and when it ends: after `steps`, or at
/// the first kinetic-energy check (every chunk_steps) at or after min_steps that finds the kinetic energy per grain
/// below rest_ke_per_grain_J.
struct PreparationPhase {
  std::string name;  // "settle", "stiffen 1" ... "stiffen N", "relax"
  GrainSpec laws;    // the grain with this phase's modulus, sliding and rolling friction
  double dt_s = 0.0;
  std::int64_t steps = 0;  // at most
  std::int64_t min_steps = 0;
  std::int64_t chunk_steps = 0;
  double rest_ke_per_grain_J = 0.0;  // 0: all its steps
};
/// Settle soft with high rolling resistance (at least as long as a grain takes to fall the box's height), stiffen
/// to the production modulus in geometric stages, then relax with the production rolling friction.
std::vector<PreparationPhase> PreparationSchedule(const BedSpec& spec);

/// What preparing a bed takes, known before anything is allocated.
struct BedEstimate {
  double bytes = 0.0;           // peak memory [B]
  double particle_steps = 0.0;  // at most: every phase run to its time limit
  double cloud_height_m = 0.0;  // of the random cloud the grains are poured from
  /// "900000 grains: about 900 MB, at most 7.6e+10 particle-steps (~2.11 h at 1e+07 particle-steps/s)".
  std::string Describe(std::int64_t count) const;
};
BedEstimate EstimateBed(const BedSpec& spec);
/// Throws InvalidArgument, before anything is allocated, if the bed cannot be made here: its cloud does not fit the
/// box, or it needs more memory than the machine has available (MemAvailable of /proc/meminfo, where readable).
/// Returns the estimate it checked.
BedEstimate RequireBedFits(const BedSpec& spec);

/// Progress of a long preparation: phase name, fraction done [0, 1], kinetic energy per grain [J]. The first call's
/// phase is "estimate: " and BedEstimate::Describe.
using BedProgress = std::function<void(const std::string& phase, double fraction, double ke_per_grain)>;

/// Where a long preparation saves its whole state, how often, and whether it continues from what is there.
struct Checkpointing {
  std::string path;        // empty: no checkpoints
  double every_s = 600.0;  // wall time between checkpoints, at most (written between chunks; 0: after every one)
  bool resume = false;     // continue from path if it holds a checkpoint (of the same spec: else InvalidArgument)
};

/// Pours and settles a bed as described by spec. The result is at rest with the production modulus and
/// rolling friction. Throws SimulationError if the bed does not settle. With checkpoint.path set it writes its state
/// there (atomically, at most every checkpoint.every_s of wall time) and removes it when done; with
/// checkpoint.resume a run continues from that state bit-identically to one never interrupted.
Particles PrepareBed(const BedSpec& spec, const BedProgress& progress = nullptr, BedStats* stats = nullptr,
                     const Checkpointing& checkpoint = {});

/// An engine other than the built-in one that prepares beds from the same PreparationSchedule (LAMMPS:
/// LammpsBedEngine). Its beds differ from the built-in engine's by integrator and rounding, so its name is part of
/// the cache key and one is never read back as the other.
struct BedEngine {
  std::string name;  // "lammps 2 ranks"; empty: the built-in engine (PrepareBed)
  std::function<Particles(const BedSpec&, const BedProgress&)> prepare;
  bool builtin() const { return !prepare; }
};

/// The key of the bed engine makes from spec: spec.CacheKey() for the built-in engine; for another, the key without the
/// built-in thread count (it does not shape that bed), followed by the engine's name.
std::string BedKey(const BedSpec& spec, const BedEngine& engine = {});

/// PrepareBed (or engine's preparation) with a disk cache in cache_dir keyed by BedKey(spec, engine): a second call
/// with the same spec and engine reads the file instead of preparing again. cache_dir empty: no cache. Checkpoints
/// are the built-in engine's.
Particles PrepareBedCached(const BedSpec& spec, const std::string& cache_dir, const BedProgress& progress = nullptr,
                           BedStats* stats = nullptr, bool* from_cache = nullptr, const Checkpointing& checkpoint = {},
                           const BedEngine& engine = {});

/// Reorders the grains along a Morton (Z-order) curve over cubic cells of cell_m, so that grains close in space are
/// close in memory: the pair loop then reads its neighbours from cache. A settled bed has lost the order it was
/// generated in (grains fall and roll). On the 40k bench bed it cut simulated L1 misses of the pair loop by 14 %.
void SortSpatially(Particles& p, double cell_m);

/// nx x ny copies of a bed prepared in a box of box_size_m, side by side in x and y: a big bed made in seconds
/// (for benchmarks) instead of hours. Where two copies meet, grains that pressed into a wall now press into each
/// other, by at most the sum of two wall overlaps (a small fraction of a radius); the packing there is a wall's, a
/// little looser than the bulk, until it is relaxed.
Particles TileBed(const Particles& bed, const Vec3& box_size_m, int nx, int ny);

void SaveParticles(const Particles& p, const std::string& path);
Particles LoadParticles(const std::string& path);

}  // namespace granular_hopper::dem
