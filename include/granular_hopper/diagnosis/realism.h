// Recordings as real rigs deliver them: post-processing of a recording's motion-capture streams (a plate's pose, a
// robot's body and foot poses) that a capture system and its logger add to the truth. Each layer is one row of
// RealismTable(); hop_conceal --realism applies them to any concealed case so that the proof runs on recordings
// that are not ideal. The robot's own streams (command, leg commands, foot wrench, IMU, joints) are on the robot's
// clock and left as they are.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "granular_hopper/diagnosis/recording.h"

namespace granular_hopper::diagnosis {

enum class Realism : std::uint8_t { kFiltered, kOcclusion, kPhase, kRate, kClock, kOutliers };

struct RealismSpec {
  Realism layer;
  const char* name;
  const char* what;  // what it does to the stream, in words (the sidecar and --help print it)
};

/// Every layer, in the order ApplyRealism applies them.
const std::vector<RealismSpec>& RealismTable();
const char* RealismName(Realism layer);
/// "all", or names separated by commas ("filtered,occlusion"); throws core::InvalidArgument naming an unknown name
/// and the known ones. Returned in table order, each once.
std::vector<Realism> ParseRealism(const std::string& list);

/// The parameters of the layers (documented in RealismTable's texts).
struct RealismSettings {
  double filter_cutoff_fraction = 0.1;  // filtered: cutoff of the noise's low-pass, as a fraction of the sample rate
  double missing_fraction = 0.04;       // occlusion: share of the samples lost
  double burst_min_s = 0.01, burst_max_s = 0.05;
  double phase_min_s = 0.8e-4, phase_max_s = 8.2e-4;  // phase: stamps this far off the release's grid
  std::vector<double> rates_hz{100.0, 120.0, 200.0, 250.0, 360.0, 500.0};  // rate: one per recording
  double jitter_fraction = 0.02;   // rate: stamp jitter, sigma as a fraction of the period
  double clock_rate_error = 5e-3;  // clock: the capture clock runs this much fast against the robot's
  int outliers = 3;                // outliers: marker swaps per stream
};

/// One motion-capture stream as a rig delivers it. `clean` is the truth at the rig's samples, `noisy` the same
/// samples with the rig's white noise (same stamps, same count). `rig_seed` draws what every stream of one capture
/// system shares (its phase, rate and clock), `stream_seed` what is the stream's own (its occlusions and marker swaps).
/// `angle` says whether component 2 is an angle (a planar pose x, z, pitch) or a position (x, y, z). Throws
/// core::InvalidArgument if the two streams do not match.
Stream DeliverStream(const Stream& clean, const Stream& noisy, const std::vector<Realism>& layers, unsigned rig_seed,
                     unsigned stream_seed, bool angle, const RealismSettings& settings = {});

/// The same for every motion-capture stream of a recording (a plate's pose; a hop's body and foot poses, sharing one
/// capture clock and one phase), in place on `noisy`.
void ApplyRealism(PlateRecording& noisy, const PlateRecording& clean, const std::vector<Realism>& layers, unsigned seed,
                  const RealismSettings& settings = {});
void ApplyRealism(HopRecording& noisy, const HopRecording& clean, const std::vector<Realism>& layers, unsigned seed,
                  const RealismSettings& settings = {});

}  // namespace granular_hopper::diagnosis
