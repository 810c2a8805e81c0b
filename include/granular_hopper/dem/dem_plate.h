// The force-driven plate on the DEM bed: the terrain backend behind `hop.launch backend:=dem`.
#pragma once

#include <iosfwd>
#include <memory>
#include <string>

#include "granular_hopper/core/plate_backend.h"
#include "granular_hopper/dem/bed.h"
#include "granular_hopper/dem/dem_world.h"
#include "granular_hopper/dem/probes.h"

namespace granular_hopper::dem {

struct DemPlateConfig {
  BedSpec bed;
  double plate_mass_kg = 0.585;
  Vec3 plate_size_m = Vec3(0.150, 0.050, 0.010);  // length (x), width (y), thickness (z)
  double plate_friction = 0.50;                   // grain-plate (Table I)
  double plate_start_back_m = 0.0;    // plate centre starts this far behind the box centre (room ahead at 30-60 deg)
  double time_step_fraction = 0.19;   // production dt = fraction x Rayleigh step (the LAMMPS anchor's 0.19)
  double rest_time_max_s = 0.08;      // the plate settles on the surface under its weight for at most this long
  double added_mass_threshold = 0.5;  // v_norm above which a grain counts as moving with the plate
  double added_mass_reach_m = 0.05;   // grains this far beyond the plate are not part of the region
  std::string cache_dir;              // prepared beds are kept here; empty: prepare every time
  double dt_override_s = 0.0;         // > 0: this production step instead of time_step_fraction (checked)
  int threads = 1;                    // for the runs (bed.threads is for its preparation, part of its cache key)
  Checkpointing checkpoint;           // of the bed's preparation (not part of the bed: a run option)
  BedEngine bed_engine;               // what prepares the bed (default: the built-in engine); in the bed's key
  void Validate() const;
  /// Largest stable production step: half the Rayleigh step of the smallest grain [s].
  double MaxTimeStep() const;
  double TimeStep() const;
};

/// Progress of the (long) bed preparation, for logs.
using DemProgress = BedProgress;

/// The config's prepared bed (or the cached one), sorted so that neighbours lie within a few cache lines.
Particles PrepareSortedBed(const DemPlateConfig& config, const DemProgress& progress, BedStats* stats,
                           bool* from_cache);
/// The bed's world at the production step, without a plate.
std::unique_ptr<DemWorld> MakeBedWorld(const DemPlateConfig& config, Particles bed);
/// The grains' contact law with the plate (or a robot's foot): the grain's laws with the plate friction.
ContactModel GrainPlateModel(const DemPlateConfig& config);

class DemPlate final : public core::PlateBackend {
 public:
  /// Prepares the bed (or reads it from the cache). Throws InvalidArgument for a bad config.
  explicit DemPlate(DemPlateConfig config, const DemProgress& progress = nullptr);
  /// On a bed made elsewhere (a tiled one for a benchmark, say) instead of the config's recipe: config.bed must
  /// describe its box and grains. The bed is sorted here and its stats measured; nothing is cached.
  DemPlate(DemPlateConfig config, Particles bed);

  /// Fresh copy of the prepared bed; the plate is lowered onto the surface and rests under its weight (up to
  /// rest_time_max_s; done once, later Resets copy the rested world), then its velocity is zeroed and the drive
  /// axis set. Positions are reported relative to
  /// the rested bottom-face centre, so the bed surface under the plate is z = 0 at t = 0.
  void Reset(double angle_rad) override;
  void Step(double drive_force_N) override;
  double TimeStep() const override { return config_.TimeStep(); }
  const core::PlateState& State() const override { return state_; }
  std::string Describe() const override;
  core::ParticleView Grains() const override;

  /// Where the next Reset places the plate: this far behind the box centre [m] (validated like the config).
  void SetPlateStartBack(double back_m);

  /// The plate's whole state (its bed, the world as it is now, where the plate started), for checkpoints.
  void Save(std::ostream& out) const;
  /// The DemPlate Save wrote, continuing where it was: no preparation, no rest. config must be the one it was made
  /// with (the caller checks, e.g. by a key). Throws std::runtime_error for a stream truncated or of another build.
  static std::unique_ptr<DemPlate> Load(DemPlateConfig config, std::istream& in);

  const DemWorld& world() const { return *world_; }
  const DemPlateConfig& config() const { return config_; }
  const BedStats& bed_stats() const { return bed_stats_; }
  bool bed_from_cache() const { return bed_from_cache_; }
  /// Where the plate's bottom-face centre rested (the origin of the reported positions), world frame of the box.
  const Vec3& origin() const { return origin_; }
  const AddedMassRegion& added_mass() const { return added_mass_; }

 private:
  struct Restoring {};
  DemPlate(DemPlateConfig config, Restoring) : config_(std::move(config)) {}
  void UpdateState();
  /// Builds the world from the bed, lowers the plate onto it, lets it rest, and keeps a copy in rested_.
  void RestPlate();

  DemPlateConfig config_;
  Particles bed_;
  BedStats bed_stats_;
  bool bed_from_cache_ = false;
  std::unique_ptr<DemWorld> world_;
  std::unique_ptr<DemWorld> rested_;  // the world with the plate at rest on the bed, for the next Reset
  Vec3 origin_ = Vec3::Zero();
  Vec3 axis_ = Vec3(0.0, 0.0, -1.0);
  core::PlateState state_;
  AddedMassRegion added_mass_;
  double peak_speed_mps_ = 0.0;  // of the plate in this trial, for eq. 2's floor speed
  std::int64_t step_ = 0;
};

}  // namespace granular_hopper::dem
