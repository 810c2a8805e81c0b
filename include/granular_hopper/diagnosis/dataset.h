// The recordings as one value the whole diagnosis takes: each trial's channels, drive angle, noise and phases, and
// the channel scales and noise levels over all trials, built once. Fits, folds, bootstrap resamples, the noise test,
// the term discovery and the report all read it; a subset (a fold or a resample) keeps the whole set's scales, so
// that every fit is scored on one scale.
#pragma once

#include <cstdint>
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

/// A channel's noise as estimated from the recordings, not assumed: an autoregressive process of order p in the
/// stream's own samples, n_k = sum_j a_j n_(k-j) + e_k (p = 0: white). Estimated from the samples each trial recorded
/// at rest before t = 0 (the plate waiting for its drive, the robot standing before its release: the truth is still,
/// so what moves is noise) when the trials have at least kMinRestSamples of them, by Burg's method pooled over them
/// with the order chosen by BIC; otherwise white, with its sigma from the high frequencies (third
/// differences) of each trial's own samples, which a coloured noise would fool (a low-pass filtered noise has little
/// there), and the report says which.
struct NoiseModel {
  enum class Source : std::uint8_t { kRest, kHighFrequency };
  Source source = Source::kHighFrequency;
  std::vector<double> ar;  // a_1 .. a_p
  double sigma = 0.0;      // marginal standard deviation [channel unit]
  double innovation_sigma = 0.0;
  std::size_t samples = 0;  // it was estimated from
  // The whitening filter: the best linear predictor from the last min(k, p) samples of a run, phi[q] (q coefficients),
  // and the factor that scales its innovation back to the marginal sigma, gain[q].
  std::vector<std::vector<double>> phi;
  std::vector<double> gain;
  // What the recorded noise itself looks like through that filter: the autocorrelation of the whitened rest at lags
  // 1.. (empty for a white model), from this many samples. A finite AR leaves a filtered noise not quite white (a
  // capture system's low-pass has zeros no AR reaches), so the whiteness test asks whether a residual is correlated
  // as the noise is, not whether it is white.
  std::vector<double> reference_acf;
  double reference_samples = 0.0;
  bool white() const { return ar.empty(); }
  const char* kind() const { return white() ? "white" : "autoregressive"; }
  const char* source_name() const { return source == Source::kRest ? "rest" : "high_frequency"; }
};
/// Rest samples (over the trials) from which the noise's colour is estimated rather than assumed.
constexpr std::size_t kMinRestSamples = 50;
/// The highest AR order tried.
constexpr int kMaxNoiseOrder = 4;
/// Lags of the whitened rest's autocorrelation a noise model keeps (ResidualTestOptions::max_lag at most).
constexpr std::size_t kReferenceLags = 10;

/// Burg's method on runs of samples of a stationary noise (each run less its own mean: a still truth), pooled over
/// the runs: the order with the lowest BIC up to max_order. Runs shorter than 4 samples are skipped; source kRest.
NoiseModel FitNoiseModel(const std::vector<std::vector<double>>& runs, int max_order = kMaxNoiseOrder);
/// A white noise model of this sigma.
NoiseModel WhiteNoise(double sigma, NoiseModel::Source source);
/// The innovations of one run of consecutive samples, scaled to the marginal sigma (what the noise test and the fits
/// see): exact for the run's first p samples too (the Durbin-Levinson predictors), the identity for white noise.
void Whiten(const NoiseModel& noise, const double* x, std::size_t n, double* out);

/// How much of one recorded channel a trial has, for the report.
struct ChannelCoverage {
  std::string topic;
  std::size_t slots = 0, recorded = 0, unslotted = 0, outliers = 0;
  double spacing_s = 0.0;
  std::vector<std::pair<double, double>> gaps;  // [t_start, t_end] from t = 0
  std::size_t expected = 0;                     // samples the stream's own rate gives over the grid's span
  /// The share of what the stream's rate would have delivered over the grid's span that is not there (gaps).
  double missing_fraction() const {
    return expected ? std::max(0.0, 1.0 - static_cast<double>(recorded) / static_cast<double>(expected)) : 0.0;
  }
};

/// One recorded trial and what the diagnosis derives from it once.
struct TrialData {
  AlignedTrial aligned;
  double angle_rad = 0.0;        // the drive's axis below the horizontal; a hop's kick-off angle
  std::vector<std::size_t> ids;  // each channel's row of the dataset's table
  // Recorded, in ids order, per grid slot: the sample of the slot (StreamView), 0 where the slot has none.
  std::vector<std::vector<double>> channels;
  std::vector<std::vector<std::uint8_t>> present;      // per channel and slot: whether it holds a sample
  std::vector<std::vector<double>> offset_s;           // per channel and slot: the sample's stamp less the slot's time
  std::vector<std::vector<std::size_t>> run_start;     // per channel: slot indices where a run of consecutive samples
                                                       // starts (the first present slot, and each after a gap)
  std::vector<std::size_t> observed;                   // per channel: slots with a sample
  std::vector<ChannelCoverage> coverage;               // per channel
  std::vector<std::vector<std::vector<double>>> rest;  // per channel: the runs recorded at rest before t = 0
  std::vector<double> noise;                           // per channel, its sigma in the channel's unit
  std::vector<Phase> phase;                            // of the recording
  double peak_force_N = 0.0, drive_end_s = 0.0;        // plate: of the drive
  bool has_terrain() const { return aligned.terrain_N.has_value(); }
  bool is_hop() const { return aligned.hop.has_value(); }
  const std::string& source() const { return aligned.source; }
  std::size_t samples() const { return aligned.t_s.size(); }
};

struct Dataset {
  std::vector<TrialData> trials;
  bool robot = false;                   // hops (ChannelTable(true)) rather than plate trials
  std::vector<double> scale;            // per table row: 1 / its largest recorded range over the trials
  std::vector<NoiseModel> noise_model;  // per table row (white and zero for a row no trial records)
  std::vector<double> noise_nrmse;      // per channel any trial records: pooled noise sigma, scaled
  std::vector<std::string> channels;    // their names
  const std::vector<ChannelSpec>& table() const { return ChannelTable(robot); }
  double noise_total = 0.0;  // the noise level over every scaled residual the fits see

  std::size_t size() const { return trials.size(); }
  /// Per table row, the fraction of independent samples each whitened sample is worth: 1 / (1 + 2 sum of the noise
  /// model's reference autocorrelation), at most 1 (a white model: 1). A low-pass noise whitened by a finite AR keeps
  /// some correlation, and a BIC that counted its samples as independent would find terms in it.
  std::vector<double> Information() const;
  /// Scaled residuals a fit sees: samples x channels over the trials.
  std::size_t ResidualCount() const;
  /// The trials at these indices (repeats allowed, as in a bootstrap resample) on this set's scales and noise.
  Dataset Subset(const std::vector<std::size_t>& indices) const;
  Dataset Without(std::size_t k) const;
};

/// Throws core::InvalidArgument for no trials, for a trial whose drive does not keep one downward direction, or for
/// plate trials and hops mixed (AlignHops' trials are hops).
Dataset MakeDataset(const std::vector<AlignedTrial>& trials);

/// A uniformly sampled series at index position x, clamped to its ends: a Catmull-Rom cubic, exact at the samples and
/// smooth in x (a linear interpolation would put a kink at every sample, where a fitted delay's trust region stalls).
/// For a model's smooth series, never a recording.
double CatmullRom(const std::vector<double>& v, double x);

/// A model's channel (a series on the trial's grid, as Resimulation::channels holds it) at the recorded sample of slot
/// i: at the sample's own stamp (a Catmull-Rom cubic at the fractional slot), so that nothing recorded is ever
/// interpolated and a stream at any phase or rate is compared where it was sampled.
double ModelAtSample(const TrialData& t, std::size_t c, const std::vector<double>& series, std::size_t i);

/// What every fit, score and test compares, for channel c of trial t against a model's series: per slot, the
/// dataset's scale times (recorded - model at the sample's stamp), passed run by run through the channel's whitening
/// filter (the identity for white noise); 0 at a slot without a sample. Writes t.samples() values.
void WhitenedResidual(const Dataset& d, const TrialData& t, std::size_t c, const std::vector<double>& series,
                      double* out);
/// The same linear map of a model's series alone (scale, sample stamps, whitening), for sensitivities.
void WhitenedModel(const Dataset& d, const TrialData& t, std::size_t c, const std::vector<double>& series, double* out);
/// The recording itself through that map.
void WhitenedRecording(const Dataset& d, const TrialData& t, std::size_t c, double* out);
/// The range (max - min) of channel c's recorded samples; 0 with fewer than two distinct values.
double RecordedRange(const TrialData& t, std::size_t c);
/// Not whitened, in the channel's unit: recorded - model at the sample's stamp, 0 where none (where and how large).
void RawResidual(const TrialData& t, std::size_t c, const std::vector<double>& series, double* out);

}  // namespace granular_hopper::diagnosis
