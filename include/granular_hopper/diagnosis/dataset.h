// The recordings as one value the whole diagnosis takes: each trial's channels, drive angle, noise and phases, and
// the channel scales and noise levels over all trials, built once. Fits, folds, bootstrap resamples, the noise test,
// the term discovery and the report all read it; a subset (a fold or a resample) keeps the whole set's scales, so
// that every fit is scored on one scale.
#pragma once

#include <string>
#include <vector>

#include "granular_hopper/core/hop_metrics.h"
#include "granular_hopper/diagnosis/recording.h"

namespace granular_hopper::diagnosis {

/// The phases a recording is split into for the residual test and the located mismatch: a plate trial's (by its
/// drive: loading, unloading, then rebound or rest) or a hop's (stance, take-off, flight up to the apex, landing
/// after it).
enum class Phase : std::uint8_t { kIdle, kLoading, kUnloading, kRebound, kRest, kStance, kTakeoff, kFlight, kLanding };
const char* PhaseName(Phase phase);
Phase PhaseOf(core::HopPhase plate_phase);

/// A channel residuals are taken on: one row of a kind's table, which reading, scaling, noise, fits, measurement
/// faults and the report iterate.
struct ChannelSpec {
  const char* name;
  const char* unit;
  bool pose;  // a position or angle from the pose stream (what a pose delay shifts)
};
/// Plate: depth (-z of the pose), slip (x), and the bed's normal (z) and tangential (x) force. Robot: the body's
/// x (from release), height and pitch, the sole centre's slip (x from release) and sinkage (-z), and the bed's
/// normal and tangential force and moment about the sole centre on the foot, an IMU's specific force (x, z of the
/// body) and pitch rate, and the position of the leg's first joint (the hip, from /joint_states).
const std::vector<ChannelSpec>& ChannelTable(bool robot);
/// Names of the plate channels: depth and slip, plus the terrain's two when the trial records its wrench.
std::vector<std::string> ChannelNames(bool with_terrain);
/// The plate channels of positions and (optionally) bed forces, in ChannelNames order.
std::vector<std::vector<double>> Channels(const std::vector<Eigen::Vector3d>& position_m,
                                          const std::vector<Eigen::Vector3d>* terrain_N);
/// The robot channels a hop records (table indices, ascending) and their series: the body's (x, z, pitch) always;
/// the sole centre's slip and sinkage, the foot wrench, the IMU's specific force and pitch rate and the leg's joint
/// when recorded.
/// x channels count from where the body and the foot stood at the release (body_x0_m, foot_x0_m).
std::vector<std::size_t> HopChannelIds(const AlignedHop& hop);
std::vector<std::vector<double>> HopChannels(const AlignedHop& hop);
/// A hop's phases from its body's motion alone (what every recording has): take-off where the body rises fastest
/// (TakeoffIndex), a window of 5 ms either side, the flight up to the highest point, the landing after it (when the
/// grid reaches past the highest point); all stance if it never rises. t uniform; body (x, z, pitch) per sample.
std::vector<Phase> HopPhases(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& body);

/// Noise standard deviation of a uniformly sampled signal, from the median absolute third difference (robust to
/// the few kinks of contact; a smooth signal's third difference is far below the noise at recording rates).
double EstimateNoise(const std::vector<double>& x);

/// One recorded trial and what the diagnosis derives from it once.
struct TrialData {
  AlignedTrial aligned;
  double angle_rad = 0.0;                        // the drive's axis below the horizontal; a hop's kick-off angle
  std::vector<std::size_t> ids;                  // each channel's row of the dataset's table
  std::vector<std::vector<double>> channels;     // recorded, in ids order
  std::vector<double> noise;                     // per channel, its sigma in the channel's unit
  std::vector<Phase> phase;                      // of the recording
  double peak_force_N = 0.0, drive_end_s = 0.0;  // plate: of the drive
  bool has_terrain() const { return aligned.terrain_N.has_value(); }
  bool is_hop() const { return aligned.hop.has_value(); }
  const std::string& source() const { return aligned.source; }
  std::size_t samples() const { return aligned.t_s.size(); }
};

struct Dataset {
  std::vector<TrialData> trials;
  bool robot = false;                 // hops (ChannelTable(true)) rather than plate trials
  std::vector<double> scale;          // per table row: 1 / its largest recorded range over the trials
  std::vector<double> noise_nrmse;    // per channel any trial records: pooled noise sigma, scaled
  std::vector<std::string> channels;  // their names
  const std::vector<ChannelSpec>& table() const { return ChannelTable(robot); }
  double noise_total = 0.0;  // the noise level over every scaled residual the fits see

  std::size_t size() const { return trials.size(); }
  /// Scaled residuals a fit sees: samples x channels over the trials.
  std::size_t ResidualCount() const;
  /// The trials at these indices (repeats allowed, as in a bootstrap resample) on this set's scales and noise.
  Dataset Subset(const std::vector<std::size_t>& indices) const;
  Dataset Without(std::size_t k) const;
};

/// Throws core::InvalidArgument for no trials, for a trial whose drive does not keep one downward direction, or for
/// plate trials and hops mixed (AlignHops' trials are hops).
Dataset MakeDataset(const std::vector<AlignedTrial>& trials);

}  // namespace granular_hopper::diagnosis
