#include "granular_hopper/diagnosis/recording.h"

#include <algorithm>
#include <cmath>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::diagnosis {

using core::FormatNumber;
using core::InvalidArgument;

namespace {

std::string Where(const std::string& source, const std::string& topic) { return "'" + source + "' " + topic; }

// Stamps for people: 13 significant digits keep microseconds of an epoch time without float noise.
std::string Stamp(double t_s) { return core::FormatShort(t_s, 13); }

}  // namespace

void ValidateStream(const Stream& s, const std::string& source, std::size_t min_samples) {
  if (s.v.size() != s.t_s.size()) {
    throw InvalidArgument(Where(source, s.topic) + ": " + std::to_string(s.t_s.size()) + " stamps but " +
                          std::to_string(s.v.size()) + " values");
  }
  if (s.size() < min_samples) {
    throw InvalidArgument(Where(source, s.topic) + " has " + std::to_string(s.size()) + " samples; at least " +
                          std::to_string(min_samples) + " are needed");
  }
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!std::isfinite(s.t_s[i])) {
      throw InvalidArgument(Where(source, s.topic) + ": stamp of sample " + std::to_string(i) + " is not finite");
    }
    if (!s.v[i].allFinite()) {
      throw InvalidArgument(Where(source, s.topic) + " at t = " + Stamp(s.t_s[i]) + " s: value (" +
                            FormatNumber(s.v[i].x()) + ", " + FormatNumber(s.v[i].y()) + ", " +
                            FormatNumber(s.v[i].z()) + ") is not finite");
    }
    if (i > 0 && s.t_s[i] < s.t_s[i - 1]) {
      throw InvalidArgument(Where(source, s.topic) + " at t = " + Stamp(s.t_s[i]) +
                            " s: the stamp goes backwards (previous " + Stamp(s.t_s[i - 1]) + " s)");
    }
  }
}

double DriveOnset(const Stream& command, const std::string& source, double threshold_fraction) {
  double peak = 0.0;
  for (const auto& f : command.v) peak = std::max(peak, f.norm());
  if (!(peak > 0.0)) throw InvalidArgument(Where(source, command.topic) + ": the drive force is zero throughout");
  const double threshold = threshold_fraction * peak;
  for (std::size_t i = 0; i < command.size(); ++i) {
    if (command.v[i].norm() > threshold) {
      if (i == 0) {
        throw InvalidArgument(Where(source, command.topic) + " at t = " + Stamp(command.t_s[0]) +
                              " s: the drive is already on at the first sample; the recording must start before "
                              "the drive's onset");
      }
      return command.t_s[i - 1];
    }
  }
  return command.t_s.front();  // not reached: the peak sample exceeds the threshold
}

std::vector<Eigen::Vector3d> Resample(const Stream& s, const std::vector<double>& grid_s, const std::string& source) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(grid_s.size());
  std::size_t k = 0;
  for (double t : grid_s) {
    if (t < s.t_s.front() || t > s.t_s.back()) {
      throw InvalidArgument(Where(source, s.topic) + ": t = " + Stamp(t) + " s is outside the recorded span [" +
                            Stamp(s.t_s.front()) + ", " + Stamp(s.t_s.back()) + "] s");
    }
    while (k + 1 < s.size() && s.t_s[k + 1] < t) ++k;
    if (k + 1 >= s.size() || s.t_s[k + 1] == s.t_s[k]) {
      out.push_back(s.v[k]);
      continue;
    }
    // t lies in [t_k, t_k+1] here.
    const double a = (t - s.t_s[k]) / (s.t_s[k + 1] - s.t_s[k]);
    out.push_back((1.0 - a) * s.v[k] + a * s.v[k + 1]);
  }
  return out;
}

AlignedTrial Align(const PlateRecording& r, double dt_s, std::size_t min_samples) {
  core::RequireIn("alignment grid step", dt_s, core::Interval::Positive(), "s");
  ValidateStream(r.command_N, r.source, min_samples);
  ValidateStream(r.position_m, r.source, min_samples);
  if (r.terrain_N) ValidateStream(*r.terrain_N, r.source, min_samples);
  AlignedTrial a;
  a.source = r.source;
  a.clock_offset_s = DriveOnset(r.command_N, r.source);
  double end = std::min(r.command_N.t_s.back(), r.position_m.t_s.back());
  if (r.terrain_N) end = std::min(end, r.terrain_N->t_s.back());
  const double start =
      std::max({a.clock_offset_s, r.position_m.t_s.front(), r.terrain_N ? r.terrain_N->t_s.front() : a.clock_offset_s});
  if (start > a.clock_offset_s) {
    throw InvalidArgument("'" + r.source + "': the pose (or terrain force) starts at " + Stamp(start) +
                          " s, after the drive's onset at " + Stamp(a.clock_offset_s) + " s");
  }
  if (!(end > a.clock_offset_s)) {
    throw InvalidArgument("'" + r.source + "': a stream ends at " + Stamp(end) + " s, not after the drive's onset at " +
                          Stamp(a.clock_offset_s) + " s");
  }
  const auto n = static_cast<std::size_t>(std::floor((end - a.clock_offset_s) / dt_s + 1e-9)) + 1;
  if (n < min_samples) {
    throw InvalidArgument("'" + r.source + "': only " + FormatNumber(end - a.clock_offset_s) +
                          " s recorded after the drive's onset, " + std::to_string(n) + " samples at dt " +
                          FormatNumber(dt_s) + " s; at least " + std::to_string(min_samples) + " are needed");
  }
  std::vector<double> grid(n);
  for (std::size_t i = 0; i < n; ++i) grid[i] = a.clock_offset_s + static_cast<double>(i) * dt_s;
  a.command_N = Resample(r.command_N, grid, r.source);
  a.position_m = Resample(r.position_m, grid, r.source);
  if (r.terrain_N) a.terrain_N = Resample(*r.terrain_N, grid, r.source);
  a.t_s.resize(n);
  for (std::size_t i = 0; i < n; ++i) a.t_s[i] = static_cast<double>(i) * dt_s;
  return a;
}

}  // namespace granular_hopper::diagnosis
