#include "granular_hopper/diagnosis/dataset.h"

#include <algorithm>
#include <cmath>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/diagnosis/compare.h"

namespace granular_hopper::diagnosis {

const char* PhaseName(Phase phase) {
  switch (phase) {
    case Phase::kIdle:
      return "idle";
    case Phase::kLoading:
      return "loading";
    case Phase::kUnloading:
      return "unloading";
    case Phase::kRebound:
      return "rebound";
    case Phase::kRest:
      return "rest";
    case Phase::kStance:
      return "stance";
    case Phase::kTakeoff:
      return "takeoff";
    case Phase::kFlight:
      return "flight";
    case Phase::kLanding:
      return "landing";
  }
  return "unknown";
}

Phase PhaseOf(core::HopPhase p) {
  switch (p) {
    case core::HopPhase::kIdle:
      return Phase::kIdle;
    case core::HopPhase::kLoading:
      return Phase::kLoading;
    case core::HopPhase::kUnloading:
      return Phase::kUnloading;
    case core::HopPhase::kRebound:
      return Phase::kRebound;
    case core::HopPhase::kRest:
      return Phase::kRest;
  }
  return Phase::kIdle;
}

const std::vector<ChannelSpec>& ChannelTable(bool robot) {
  static const std::vector<ChannelSpec> plate{
      {"depth", "m", true}, {"slip", "m", true}, {"terrain_normal", "N", false}, {"terrain_tangential", "N", false}};
  static const std::vector<ChannelSpec> hop{{"body_x", "m", true},
                                            {"body_z", "m", true},
                                            {"body_pitch", "rad", true},
                                            {"foot_slip", "m", true},
                                            {"foot_sinkage", "m", true},
                                            {"foot_normal", "N", false},
                                            {"foot_tangential", "N", false},
                                            {"foot_moment", "N m", false},
                                            {"imu_accel_x", "m/s^2", false},
                                            {"imu_accel_z", "m/s^2", false},
                                            {"imu_pitch_rate", "rad/s", false},
                                            {"leg_joint", "rad", false}};
  return robot ? hop : plate;
}

std::vector<std::size_t> HopChannelIds(const AlignedHop& h) {
  // Each stream's channels in ChannelTable(true) order, when the hop records it.
  const std::pair<bool, std::vector<std::size_t>> streams[] = {{h.body_recorded, {0, 1, 2}},
                                                               {h.foot.has_value(), {3, 4}},
                                                               {h.foot_wrench.has_value(), {5, 6, 7}},
                                                               {h.imu.has_value(), {8, 9, 10}},
                                                               {h.leg_joint.has_value(), {11}}};
  std::vector<std::size_t> ids;
  for (const auto& [recorded, channels] : streams) {
    if (recorded)
      for (std::size_t c : channels) ids.push_back(c);
  }
  return ids;
}

std::vector<std::vector<double>> HopChannels(const AlignedHop& h) {
  std::vector<std::vector<double>> c(HopChannelIds(h).size());
  for (auto& x : c) x.reserve(h.body.size());
  for (std::size_t i = 0; i < h.body.size(); ++i) {
    std::size_t j = 0;
    if (h.body_recorded) {
      c[j++].push_back(h.body[i].x() - h.body_x0_m);
      c[j++].push_back(h.body[i].y());
      c[j++].push_back(h.body[i].z());
    }
    if (h.foot) {
      c[j++].push_back((*h.foot)[i].x() - h.foot_x0_m);
      c[j++].push_back(-(*h.foot)[i].y());
    }
    if (h.foot_wrench) {
      c[j++].push_back((*h.foot_wrench)[i].y());
      c[j++].push_back((*h.foot_wrench)[i].x());
      c[j++].push_back((*h.foot_wrench)[i].z());
    }
    if (h.imu) {
      for (int k = 0; k < 3; ++k) c[j++].push_back((*h.imu)[i][k]);
    }
    if (h.leg_joint) c[j++].push_back((*h.leg_joint)[i]);
  }
  return c;
}

// The take-off window: this much either side of the take-off [s].
constexpr double kTakeoffHalfS = 0.005;

std::vector<Phase> HopPhases(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& body) {
  const std::size_t n = t.size();
  std::vector<Phase> phase(n, Phase::kStance);
  const std::size_t takeoff = TakeoffIndex(t, body);
  if (takeoff == 0) return phase;
  std::size_t apex = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (body[i].y() > body[apex].y()) apex = i;
  }
  // Landing only when the grid reaches past the highest point (the whole flight kept).
  const bool has_apex = apex + 1 < n;
  for (std::size_t i = 0; i < n; ++i) {
    const double since = t[i] - t[takeoff];
    phase[i] = since < -kTakeoffHalfS   ? Phase::kStance
               : since <= kTakeoffHalfS ? Phase::kTakeoff
               : !has_apex || i <= apex ? Phase::kFlight
                                        : Phase::kLanding;
  }
  return phase;
}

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

TrialData MakeHopData(const AlignedTrial& a) {
  TrialData t;
  t.aligned = a;
  const AlignedHop& h = *a.hop;
  t.angle_rad = h.kickoff.angle_rad;
  t.ids = HopChannelIds(h);
  t.channels = HopChannels(h);
  for (const auto& c : t.channels) t.noise.push_back(EstimateNoise(c));
  t.phase = HopPhases(a.t_s, h.body);
  // A force-profile kick-off's peak and end, for designs scaled like it (a spring release has neither).
  if (h.kickoff.profile && h.kickoff.drive != HopKickoff::Drive::kSpring) {
    for (double s : a.t_s) {
      const double f = h.kickoff.profile->Force(s);
      t.peak_force_N = std::max(t.peak_force_N, f);
      if (f > 0.0) t.drive_end_s = s;
    }
  }
  return t;
}

TrialData MakeTrialData(const AlignedTrial& a) {
  if (a.hop) return MakeHopData(a);
  TrialData t;
  t.aligned = a;
  t.angle_rad = DriveAngle(a);
  t.channels = Channels(a.position_m, a.terrain_N ? &*a.terrain_N : nullptr);
  for (std::size_t c = 0; c < t.channels.size(); ++c) t.ids.push_back(c);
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
    t.phase.push_back(i < peak                            ? Phase::kLoading
                      : a.t_s[i] <= t.drive_end_s + 1e-12 ? Phase::kUnloading
                                                          : Phase::kRest);
  }
  return t;
}

// Pooled noise per channel, scaled, and the level over every residual.
void SetNoise(Dataset& d) {
  const std::size_t rows = d.table().size();
  std::vector<double> sum(rows, 0.0), count(rows, 0.0);
  double all = 0.0, all_count = 0.0;
  for (const TrialData& t : d.trials) {
    for (std::size_t c = 0; c < t.channels.size(); ++c) {
      const std::size_t id = t.ids[c];
      const double s = t.noise[c] * d.scale[id];
      const double n = static_cast<double>(t.channels[c].size());
      sum[id] += s * s * n;
      count[id] += n;
    }
  }
  d.noise_nrmse.clear();
  d.channels.clear();
  for (std::size_t c = 0; c < rows; ++c) {
    if (count[c] > 0.0) {
      d.noise_nrmse.push_back(std::sqrt(sum[c] / count[c]));
      d.channels.push_back(d.table()[c].name);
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
  d.robot = robot;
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
  d.robot = trials.front().hop.has_value();
  std::vector<double> range(d.table().size(), 0.0);
  for (const AlignedTrial& a : trials) {
    if (a.hop.has_value() != d.robot)
      throw core::InvalidArgument("'" + a.source + "' is a " + (a.hop ? "hop" : "plate trial") + " but '" +
                                  trials.front().source + "' is a " + (d.robot ? "hop" : "plate trial") +
                                  ": one diagnosis takes recordings of one kind");
    d.trials.push_back(MakeTrialData(a));
    const TrialData& t = d.trials.back();
    for (std::size_t c = 0; c < t.channels.size(); ++c) {
      const auto [lo, hi] = std::minmax_element(t.channels[c].begin(), t.channels[c].end());
      range[t.ids[c]] = std::max(range[t.ids[c]], *hi - *lo);
    }
  }
  // One scale per channel over every trial, not per trial: a channel that barely moves in one trial (slip at 90 deg)
  // would otherwise be noise magnified to order one.
  for (double r : range) d.scale.push_back(r > 0.0 ? 1.0 / r : 1.0);
  SetNoise(d);
  return d;
}

}  // namespace granular_hopper::diagnosis
