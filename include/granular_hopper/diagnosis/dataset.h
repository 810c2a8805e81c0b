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

/// Names of the channels residuals are taken on: depth (-z of the pose) and slip (x), plus the bed's normal (z) and
/// tangential (x) force when the trial records the terrain wrench.
std::vector<std::string> ChannelNames(bool with_terrain);
/// The channels of positions and (optionally) bed forces, in ChannelNames order.
std::vector<std::vector<double>> Channels(const std::vector<Eigen::Vector3d>& position_m,
                                          const std::vector<Eigen::Vector3d>* terrain_N);
constexpr std::size_t kMaxChannels = 4;

/// Noise standard deviation of a uniformly sampled signal, from the median absolute third difference (robust to
/// the few kinks of contact; a smooth signal's third difference is far below the noise at recording rates).
double EstimateNoise(const std::vector<double>& x);

/// One recorded trial and what the diagnosis derives from it once.
struct TrialData {
  AlignedTrial aligned;
  double angle_rad = 0.0;                     // the drive's axis below the horizontal
  std::vector<std::vector<double>> channels;  // recorded, ChannelNames(has_terrain()) order
  std::vector<double> noise;                  // per channel, its sigma in the channel's unit
  std::vector<core::HopPhase> phase;          // of the recording: loading, unloading (by the drive), rest (after it)
  double peak_force_N = 0.0, drive_end_s = 0.0;
  bool has_terrain() const { return aligned.terrain_N.has_value(); }
  const std::string& source() const { return aligned.source; }
  std::size_t samples() const { return aligned.t_s.size(); }
};

struct Dataset {
  std::vector<TrialData> trials;
  std::vector<double> scale;          // per channel (all kMaxChannels): 1 / its largest recorded range over the trials
  std::vector<double> noise_nrmse;    // per channel any trial records: pooled noise sigma, scaled
  std::vector<std::string> channels;  // their names
  double noise_total = 0.0;           // the noise level over every scaled residual the fits see

  std::size_t size() const { return trials.size(); }
  /// Scaled residuals a fit sees: samples x channels over the trials.
  std::size_t ResidualCount() const;
  /// The trials at these indices (repeats allowed, as in a bootstrap resample) on this set's scales and noise.
  Dataset Subset(const std::vector<std::size_t>& indices) const;
  Dataset Without(std::size_t k) const;
};

/// Throws core::InvalidArgument for no trials, or for a trial whose drive does not keep one downward direction.
Dataset MakeDataset(const std::vector<AlignedTrial>& trials);

}  // namespace granular_hopper::diagnosis
