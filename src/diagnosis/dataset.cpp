#include "granular_hopper/diagnosis/dataset.h"

#include <algorithm>
#include <cmath>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/diagnosis/compare.h"

namespace granular_hopper::diagnosis {

std::vector<std::string> ChannelNames(bool with_terrain) {
  std::vector<std::string> names{"depth", "slip"};
  if (with_terrain) names.insert(names.end(), {"terrain_normal", "terrain_tangential"});
  return names;
}

std::vector<std::vector<double>> Channels(const std::vector<Eigen::Vector3d>& position_m,
                                          const std::vector<Eigen::Vector3d>* terrain_N) {
  std::vector<std::vector<double>> c(terrain_N ? 4 : 2);
  for (auto& x : c) x.reserve(position_m.size());
  for (std::size_t i = 0; i < position_m.size(); ++i) {
    c[0].push_back(-position_m[i].z());
    c[1].push_back(position_m[i].x());
    if (terrain_N) {
      c[2].push_back((*terrain_N)[i].z());
      c[3].push_back((*terrain_N)[i].x());
    }
  }
  return c;
}

double EstimateNoise(const std::vector<double>& x) {
  if (x.size() < 8) return 0.0;
  std::vector<double> d;
  d.reserve(x.size());
  for (std::size_t i = 3; i < x.size(); ++i) d.push_back(std::abs(x[i] - 3.0 * x[i - 1] + 3.0 * x[i - 2] - x[i - 3]));
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  // White noise of sigma: the third difference has sigma sqrt(20), and the median of |N(0, s)| is 0.6745 s.
  return d[d.size() / 2] / (0.6745 * std::sqrt(20.0));
}

namespace {

TrialData MakeTrialData(const AlignedTrial& a) {
  TrialData t;
  t.aligned = a;
  t.angle_rad = DriveAngle(a);
  t.channels = Channels(a.position_m, a.terrain_N ? &*a.terrain_N : nullptr);
  for (const auto& c : t.channels) t.noise.push_back(EstimateNoise(c));
  std::size_t peak = 0;
  for (std::size_t i = 0; i < a.t_s.size(); ++i) {
    const double f = a.command_N[i].norm();
    if (f > a.command_N[peak].norm()) peak = i;
    if (f > 0.0) t.drive_end_s = a.t_s[i];
  }
  t.peak_force_N = a.command_N[peak].norm();
  // The recording's own phases, so that the cells of a residual test are the same whatever model is compared.
  for (std::size_t i = 0; i < a.t_s.size(); ++i) {
    t.phase.push_back(i < peak                            ? core::HopPhase::kLoading
                      : a.t_s[i] <= t.drive_end_s + 1e-12 ? core::HopPhase::kUnloading
                                                          : core::HopPhase::kRest);
  }
  return t;
}

// Pooled noise per channel, scaled, and the level over every residual.
void SetNoise(Dataset& d) {
  std::vector<double> sum(kMaxChannels, 0.0), count(kMaxChannels, 0.0);
  double all = 0.0, all_count = 0.0;
  for (const TrialData& t : d.trials) {
    for (std::size_t c = 0; c < t.channels.size(); ++c) {
      const double s = t.noise[c] * d.scale[c];
      const double n = static_cast<double>(t.channels[c].size());
      sum[c] += s * s * n;
      count[c] += n;
    }
  }
  d.noise_nrmse.clear();
  d.channels.clear();
  const std::vector<std::string> names = ChannelNames(true);
  for (std::size_t c = 0; c < kMaxChannels; ++c) {
    if (count[c] > 0.0) {
      d.noise_nrmse.push_back(std::sqrt(sum[c] / count[c]));
      d.channels.push_back(names[c]);
      all += sum[c];
      all_count += count[c];
    }
  }
  d.noise_total = all_count > 0.0 ? std::sqrt(all / all_count) : 0.0;
}

}  // namespace

std::size_t Dataset::ResidualCount() const {
  std::size_t n = 0;
  for (const TrialData& t : trials) n += t.samples() * t.channels.size();
  return n;
}

Dataset Dataset::Subset(const std::vector<std::size_t>& indices) const {
  Dataset d;
  d.scale = scale;
  d.noise_nrmse = noise_nrmse;
  d.channels = channels;
  d.noise_total = noise_total;
  for (std::size_t k : indices) d.trials.push_back(trials.at(k));
  return d;
}

Dataset Dataset::Without(std::size_t k) const {
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < trials.size(); ++i) {
    if (i != k) keep.push_back(i);
  }
  return Subset(keep);
}

Dataset MakeDataset(const std::vector<AlignedTrial>& trials) {
  if (trials.empty()) throw core::InvalidArgument("the diagnosis needs at least one recorded trial");
  Dataset d;
  std::vector<double> range(kMaxChannels, 0.0);
  for (const AlignedTrial& a : trials) {
    d.trials.push_back(MakeTrialData(a));
    const auto& channels = d.trials.back().channels;
    for (std::size_t c = 0; c < channels.size(); ++c) {
      const auto [lo, hi] = std::minmax_element(channels[c].begin(), channels[c].end());
      range[c] = std::max(range[c], *hi - *lo);
    }
  }
  // One scale per channel over every trial, not per trial: a channel that barely moves in one trial (slip at 90 deg)
  // would otherwise be noise magnified to order one.
  for (double r : range) d.scale.push_back(r > 0.0 ? 1.0 / r : 1.0);
  SetNoise(d);
  return d;
}

}  // namespace granular_hopper::diagnosis
