// Recorded trials as the diagnosis reads them (input and alignment), independent of ROS.
//
// A plate trial is the schema of standard topics a real rig can write: the drive's force on the plate, the pose of
// its bottom-face centre and, optionally, the force the bed exerts on it; world frame, z up, SI units, the bed
// surface at z = 0 at the start. Times are the messages' header stamps. Alignment puts every trial on a common
// grid whose t = 0 is the drive's onset, which removes a constant offset between the rig's clock and the trial's.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace granular_hopper::diagnosis {

/// One recorded topic: header stamps [s] and a 3-vector per stamp.
struct Stream {
  std::string topic;
  std::vector<double> t_s;
  std::vector<Eigen::Vector3d> v;
  std::size_t size() const { return t_s.size(); }
};

struct PlateRecording {
  std::string source;               // where it came from (a bag path), named in every error
  Stream command_N;                 // force the drive applies to the plate
  Stream position_m;                // position of the plate's bottom-face centre
  std::optional<Stream> terrain_N;  // force of the bed on the plate, when recorded
  std::string config_yaml;          // the model the recording was simulated with, if it says
};

/// Throws core::InvalidArgument naming source, topic and the stamp: fewer than min_samples samples, a stamp or value
/// that is not finite, or a stamp earlier than the one before it.
void ValidateStream(const Stream& s, const std::string& source, std::size_t min_samples);

/// Stamp of the drive's onset: the last sample at or below threshold_fraction of the peak force magnitude before
/// the force first rises above it. Throws if the force never rises, or is already above it at the first sample
/// (the recording starts after the onset).
double DriveOnset(const Stream& command, const std::string& source, double threshold_fraction = 1e-3);

/// Linear interpolation of s at the grid times; throws if a grid time lies outside the stream's span.
std::vector<Eigen::Vector3d> Resample(const Stream& s, const std::vector<double>& grid_s, const std::string& source);

/// A trial on its own uniform grid, t = 0 at the drive's onset.
struct AlignedTrial {
  std::string source;
  double clock_offset_s = 0.0;  // recorded stamp of t = 0
  std::vector<double> t_s;
  std::vector<Eigen::Vector3d> command_N, position_m;
  std::optional<std::vector<Eigen::Vector3d>> terrain_N;
};

/// Validates every stream (at least min_samples each), finds the onset, and resamples all streams at dt_s from
/// the onset to the end of the shortest stream. Throws core::InvalidArgument naming what is wrong.
AlignedTrial Align(const PlateRecording& r, double dt_s, std::size_t min_samples = 10);

}  // namespace granular_hopper::diagnosis
