#include "granular_hopper/diagnosis/realism.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::diagnosis {

const std::vector<RealismSpec>& RealismTable() {
  static const std::vector<RealismSpec> table{
      {Realism::kFiltered, "filtered",
       "the noise low-pass filtered (2nd-order Butterworth at a tenth of the sample rate, causal) and scaled back to "
       "its sigma, as a capture system's smoothing delivers it"},
      {Realism::kOcclusion, "occlusion",
       "4 % of the samples lost in bursts of 10 to 50 ms (markers hidden), each stream its own"},
      {Realism::kPhase, "phase", "stamps 0.08 to 0.82 ms off the release's grid (the rig is not locked to it)"},
      {Realism::kRate, "rate", "resampled at 100 to 500 Hz (one rate per recording) with 2 % stamp jitter"},
      {Realism::kClock, "clock", "the capture clock runs 0.5 % fast against the robot's, synchronised at its start"},
      {Realism::kOutliers, "outliers", "3 marker swaps per stream: one pose 0.5 to 2 m (or 1 to 3 rad) off"}};
  return table;
}

const char* RealismName(Realism layer) {
  for (const RealismSpec& s : RealismTable()) {
    if (s.layer == layer) return s.name;
  }
  return "unknown";
}

std::vector<Realism> ParseRealism(const std::string& list) {
  std::vector<bool> chosen(RealismTable().size(), false);
  std::size_t start = 0;
  while (start <= list.size()) {
    const std::size_t comma = std::min(list.find(',', start), list.size());
    const std::string name = list.substr(start, comma - start);
    bool known = false;
    for (std::size_t i = 0; i < RealismTable().size(); ++i) {
      if (name == "all" || name == RealismTable()[i].name) chosen[i] = true, known = true;
    }
    if (!known) {
      std::string names = "all";
      for (const RealismSpec& s : RealismTable()) names += std::string(", ") + s.name;
      throw core::InvalidArgument("realism layer '" + name + "' is not known: expected " + names +
                                  " (several separated by commas)");
    }
    start = comma + 1;
  }
  std::vector<Realism> out;
  for (std::size_t i = 0; i < chosen.size(); ++i) {
    if (chosen[i]) out.push_back(RealismTable()[i].layer);
  }
  return out;
}

namespace {

bool Has(const std::vector<Realism>& layers, Realism l) {
  return std::find(layers.begin(), layers.end(), l) != layers.end();
}

// The truth between its samples: a cubic Hermite with Catmull-Rom slopes (non-uniform stamps), clamped at the ends.
// It interpolates the noise-free truth, which is smooth at a rig's rates.
Eigen::Vector3d CleanAt(const Stream& s, double tau) {
  const std::size_t n = s.size();
  if (tau <= s.t_s.front()) return s.v.front();
  if (tau >= s.t_s.back()) return s.v.back();
  const std::size_t k = static_cast<std::size_t>(std::upper_bound(s.t_s.begin(), s.t_s.end(), tau) - s.t_s.begin()) - 1;
  const double t0 = s.t_s[k], t1 = s.t_s[k + 1], h = t1 - t0;
  if (!(h > 0.0)) return s.v[k + 1];
  auto slope = [&](std::size_t i) -> Eigen::Vector3d {
    const std::size_t lo = i > 0 ? i - 1 : 0, hi = std::min(n - 1, i + 1);
    const double dt = s.t_s[hi] - s.t_s[lo];
    return dt > 0.0 ? Eigen::Vector3d((s.v[hi] - s.v[lo]) / dt) : Eigen::Vector3d::Zero();
  };
  const double u = (tau - t0) / h, u2 = u * u, u3 = u2 * u;
  return (2 * u3 - 3 * u2 + 1) * s.v[k] + (u3 - 2 * u2 + u) * h * slope(k) + (-2 * u3 + 3 * u2) * s.v[k + 1] +
         (u3 - u2) * h * slope(k + 1);
}

// White noise through a causal 2nd-order Butterworth low-pass (bilinear transform) at `cutoff` of the sample rate,
// scaled by the filter's own noise gain so that its sigma is the input's. The filter has run long before the
// recording starts (a capture system filters continuously): it is started on `warmup` samples of white noise of the
// input's sigma, so that the first samples (the rest before the trial) are as noisy as the rest.
std::vector<double> LowPass(const std::vector<double>& x, double cutoff, std::mt19937& warmup) {
  const double k = std::tan(M_PI * cutoff), norm = 1.0 / (1.0 + std::sqrt(2.0) * k + k * k);
  const double b0 = k * k * norm, b1 = 2.0 * b0, b2 = b0;
  const double a1 = 2.0 * (k * k - 1.0) * norm, a2 = (1.0 - std::sqrt(2.0) * k + k * k) * norm;
  auto run = [&](const std::vector<double>& in) {
    std::vector<double> y(in.size(), 0.0);
    double x1 = 0.0, x2 = 0.0, y1 = 0.0, y2 = 0.0;
    for (std::size_t i = 0; i < in.size(); ++i) {
      y[i] = b0 * in[i] + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
      x2 = x1, x1 = in[i], y2 = y1, y1 = y[i];
    }
    return y;
  };
  std::vector<double> impulse(4096, 0.0);
  impulse[0] = 1.0;
  double gain = 0.0;
  for (double h : run(impulse)) gain += h * h;
  double ss = 0.0;
  for (double v : x) ss += v * v;
  std::normal_distribution<double> white(0.0, x.empty() ? 0.0 : std::sqrt(ss / static_cast<double>(x.size())));
  const std::size_t lead = 1000;
  std::vector<double> padded(lead);
  for (double& v : padded) v = white(warmup);
  padded.insert(padded.end(), x.begin(), x.end());
  std::vector<double> y = run(padded);
  y.erase(y.begin(), y.begin() + static_cast<std::ptrdiff_t>(lead));
  for (double& v : y) v /= std::sqrt(gain);
  return y;
}

// Samples at either end a rig always delivers: the stream starts before the trial and is stopped after it.
constexpr std::size_t kKeptEnds = 10;

}  // namespace

Stream DeliverStream(const Stream& clean, const Stream& noisy, const std::vector<Realism>& layers, unsigned rig_seed,
                     unsigned stream_seed, bool angle, const RealismSettings& settings) {
  if (clean.size() != noisy.size() || clean.t_s != noisy.t_s || clean.size() < 2 * kKeptEnds + 2) {
    throw core::InvalidArgument("realism: " + noisy.topic + " and its noise-free copy must share their stamps (" +
                                std::to_string(noisy.size()) + " and " + std::to_string(clean.size()) +
                                " samples; at least " + std::to_string(2 * kKeptEnds + 2) + ")");
  }
  const std::size_t n = clean.size();
  std::mt19937 rig(rig_seed), own(stream_seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  // The rig's draws come first and in a fixed order, so that every stream of one rig gets the same ones.
  const double phase = settings.phase_min_s + (settings.phase_max_s - settings.phase_min_s) * unit(rig);
  const double rate = settings.rates_hz.at(
      std::min(settings.rates_hz.size() - 1, static_cast<std::size_t>(unit(rig) * settings.rates_hz.size())));
  std::vector<Eigen::Vector3d> noise(n);
  for (std::size_t i = 0; i < n; ++i) noise[i] = noisy.v[i] - clean.v[i];
  if (Has(layers, Realism::kFiltered)) {
    for (int c = 0; c < 3; ++c) {
      std::vector<double> x(n);
      for (std::size_t i = 0; i < n; ++i) x[i] = noise[i][c];
      const std::vector<double> y = LowPass(x, settings.filter_cutoff_fraction, own);
      for (std::size_t i = 0; i < n; ++i) noise[i][c] = y[i];
    }
  }
  // The rig's own stamps, and for each the original sample whose noise it carries.
  std::vector<double> stamps;
  std::vector<std::size_t> source;
  const double t_first = clean.t_s.front(), t_last = clean.t_s.back();
  const double shift = Has(layers, Realism::kPhase) ? phase : 0.0;
  if (Has(layers, Realism::kRate)) {
    const double period = 1.0 / rate;
    std::normal_distribution<double> jitter(0.0, settings.jitter_fraction * period);
    for (std::size_t j = 0;; ++j) {
      const double tau =
          t_first + shift + static_cast<double>(j) * period + std::clamp(jitter(own), -0.25 * period, 0.25 * period);
      if (tau > t_last) break;
      stamps.push_back(tau);
    }
  } else {
    for (double t : clean.t_s) {
      if (t + shift <= t_last) stamps.push_back(t + shift);
    }
  }
  for (double tau : stamps) {
    const auto it = std::lower_bound(clean.t_s.begin(), clean.t_s.end(), tau);
    std::size_t i = static_cast<std::size_t>(it - clean.t_s.begin());
    if (i >= n || (i > 0 && tau - clean.t_s[i - 1] < clean.t_s[i] - tau)) --i;
    source.push_back(std::min(i, n - 1));
  }
  Stream out;
  out.topic = noisy.topic;
  const bool restamped = Has(layers, Realism::kRate) || shift != 0.0;
  for (std::size_t j = 0; j < stamps.size(); ++j) {
    out.t_s.push_back(stamps[j]);
    out.v.push_back((restamped ? CleanAt(clean, stamps[j]) : clean.v[source[j]]) + noise[source[j]]);
  }
  if (Has(layers, Realism::kClock)) {
    // The clocks agree at the stream's start and drift apart from there.
    const double t0 = out.t_s.front();
    for (double& t : out.t_s) t = t0 + (t - t0) * (1.0 + settings.clock_rate_error);
  }
  const std::size_t m = out.size();
  std::vector<bool> keep(m, true);
  if (Has(layers, Realism::kOcclusion) && m > 2 * kKeptEnds) {
    const double spacing = MedianSpacing(out.t_s);
    const auto target = static_cast<std::size_t>(std::llround(settings.missing_fraction * static_cast<double>(m)));
    std::size_t lost = 0;
    for (int tries = 0; lost < target && tries < 1000; ++tries) {
      const double length = settings.burst_min_s + (settings.burst_max_s - settings.burst_min_s) * unit(own);
      const auto count = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(length / spacing)));
      if (m < 2 * kKeptEnds + count) break;
      const auto first =
          kKeptEnds + static_cast<std::size_t>(unit(own) * static_cast<double>(m - 2 * kKeptEnds - count));
      for (std::size_t i = first; i < first + count && lost < target; ++i) {
        if (keep[i]) keep[i] = false, ++lost;
      }
    }
  }
  if (Has(layers, Realism::kOutliers) && m > 2 * kKeptEnds) {
    for (int k = 0; k < settings.outliers; ++k) {
      const auto i = kKeptEnds + static_cast<std::size_t>(unit(own) * static_cast<double>(m - 2 * kKeptEnds));
      const double sign = unit(own) < 0.5 ? -1.0 : 1.0;
      const double pick = unit(own);
      // A marker swap puts the body where another marker set is: metres away, or turned by radians.
      if (angle && pick < 1.0 / 3.0) {
        out.v[i][2] += sign * (1.0 + 2.0 * unit(own));
      } else {
        const int c = pick < 2.0 / 3.0 ? 0 : (angle ? 1 : 2);
        out.v[i][c] += sign * (0.5 + 1.5 * unit(own));
      }
    }
  }
  Stream delivered;
  delivered.topic = out.topic;
  for (std::size_t i = 0; i < m; ++i) {
    if (!keep[i]) continue;
    delivered.t_s.push_back(out.t_s[i]);
    delivered.v.push_back(out.v[i]);
  }
  return delivered;
}

void ApplyRealism(PlateRecording& noisy, const PlateRecording& clean, const std::vector<Realism>& layers, unsigned seed,
                  const RealismSettings& settings) {
  noisy.position_m = DeliverStream(clean.position_m, noisy.position_m, layers, seed, seed + 1u, false, settings);
}

void ApplyRealism(HopRecording& noisy, const HopRecording& clean, const std::vector<Realism>& layers, unsigned seed,
                  const RealismSettings& settings) {
  if (noisy.body_pose && clean.body_pose)
    noisy.body_pose = DeliverStream(*clean.body_pose, *noisy.body_pose, layers, seed, seed + 1u, true, settings);
  if (noisy.foot_pose && clean.foot_pose)
    noisy.foot_pose = DeliverStream(*clean.foot_pose, *noisy.foot_pose, layers, seed, seed + 2u, true, settings);
}

}  // namespace granular_hopper::diagnosis
