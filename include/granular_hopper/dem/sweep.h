// The paper's DEM study (§III, Fig. 6-10): the same kick at several angles, with the figures' data.
#pragma once

#include <string>
#include <vector>

#include "granular_hopper/core/hop_metrics.h"
#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/dem/dem_plate.h"

namespace granular_hopper::dem {

/// One grain of a field slice (the band of grains across the plate's width), in the trial frame.
struct SliceGrain {
  double x, z, radius, v_norm, horizontal, vertical;
};

struct FieldSlice {
  double t_s = 0.0;
  std::vector<SliceGrain> grains;
  core::PlateState plate;
};

/// One sample of a trial's time series.
struct TrialSample {
  core::PlateState state;
  AddedMassRegion added_mass;
  core::HopPhase phase = core::HopPhase::kIdle;
};

/// Where a trial ran: what its clearances are measured against. B is the box frame (origin at the floor's corner),
/// W the trial frame of the reported positions (its origin where the plate's bottom-face centre rested).
struct TrialGeometry {
  Vec3 box_size_m = Vec3::Zero();  // zero: unknown (no clearances)
  Vec3 plate_size_m = Vec3::Zero();
  Vec3 p_BW_m = Vec3::Zero();  // position of W's origin in B
};

/// The geometry of the trials the plate backend runs.
TrialGeometry TrialGeometryOf(const DemPlate& plate);

struct SweepTrial {
  double angle_deg = 0.0;
  double start_back_m = 0.0;
  core::KickoffProfile profile = core::PaperProfile(1.0);
  std::vector<TrialSample> samples;  // at the sweep's sample rate
  std::vector<FieldSlice> slices;    // at t_end / 2 and t_end (Fig. 8, 9)
  core::HopMetrics metrics;          // final
  // The paper's "stable phase": the drive window where the plate moves at least half its peak speed.
  double mu_eff_steady = 0.0;
  // The same window's ratio of the whole bed force's in-plane part to its normal part (all six faces, so the front
  // face's bulldozing counts as tangential): the other reading of "the tangential to normal force experienced by
  // the plate" (paper, Fig. 10).
  double mu_total_steady = 0.0;
  double added_mass_kg = 0.0, added_mass_thickness_m = 0.0, added_mass_offset_m = 0.0;  // means over it
  double final_depth_m = 0.0;  // along the force axis at the end of the drive
  double peak_speed_mps = 0.0;
  // Closest approach over the whole trial of the plate's bottom face to the floor, and of its front or back face to
  // the box's end wall ahead or behind (NaN where the geometry is unknown): a result from a box too small for it
  // depends on the box.
  double floor_clearance_m = 0.0, end_wall_clearance_m = 0.0;
  TrialGeometry geometry;
  double wall_time_s = 0.0;
  BedStats bed;  // of the prepared bed every angle starts from
};

struct SweepOptions {
  std::vector<double> angles_deg{90.0, 60.0, 30.0};
  double f_max_N = 500.0;
  double t_end_s = 0.1;
  double post_drive_s = 0.02;
  std::int64_t max_steps = core::kDefaultMaxTrialSteps;  // per angle, as simulation.max_steps
  double sample_rate_hz = 2000.0;
  /// The plate starts this fraction of the free room behind centre, times cos(angle), so it has room ahead.
  double start_back_fraction = 0.8;
  /// Where the sweep saves its state (finished angles, the one under way with the whole DEM world), at most every
  /// every_s of wall time and after each angle; with resume it continues from there bit-identically. The bed's
  /// own preparation has its checkpoint in the plate config.
  Checkpointing checkpoint;
};

/// Progress: angle, fraction of that trial done, wall seconds so far.
using SweepProgress = std::function<void(double angle_deg, double fraction, double wall_s)>;

/// One column of sweep.csv (name, in SI units) and of dem_sweep's console table (label, value x scale, printed
/// with `precision` decimals; -1: %g). sweep.csv and the console iterate this one list.
struct SweepColumn {
  const char* name;
  double SweepTrial::*field;
  const char* label;
  double scale;
  int precision;
};
const std::vector<SweepColumn>& SweepColumns();

/// Fills a trial's summary from its samples: peak speed, the depth at the drive's end, the means over the stable
/// phase (steady mu_eff both ways, the added-mass region where it was measured) and, from its geometry, the
/// clearances.
void SummarizeSweepTrial(SweepTrial& trial);

/// One line for each trial whose plate came nearer the floor or an end wall than reach_m (the co-moving grains'
/// reach, dem.added_mass.reach): such a result may depend on the box.
std::vector<std::string> BoxWarnings(const std::vector<SweepTrial>& trials, double reach_m);

/// Runs every angle on a fresh copy of one prepared bed. With options.checkpoint.resume and a checkpoint of the
/// same sweep (bed, plate, options and threads; else InvalidArgument naming both) it starts where that one was.
/// The checkpoint is removed when the sweep is done.
std::vector<SweepTrial> RunSweep(const DemPlateConfig& config, const SweepOptions& options,
                                 const SweepProgress& progress = nullptr, const DemProgress& bed_progress = nullptr);

/// Writes trial_<angle>.csv (time series), field_<angle>_<t>.csv (slices), sweep.csv (the table) and
/// friction_table.yaml (mu(theta) for the ROM) into dir (which must exist).
void WriteSweep(const std::vector<SweepTrial>& trials, const std::string& dir, const std::string& source);

}  // namespace granular_hopper::dem
