#include "granular_hopper/diagnosis/measurement.h"

#include <algorithm>
#include <cmath>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::diagnosis {

namespace {

// A gain within this of one is what any fit leaves; a miscalibrated sensor is off by more.
constexpr double kMinGainError = 0.01;
// A channel reading more than 50 % off is a broken sensor, not a gain error.
constexpr double kMaxGain = 1.5;

double StepOf(const Dataset& data) {
  const auto& t = data.trials.front().aligned.t_s;
  return t.size() > 1 ? t[1] - t[0] : 1e-3;
}

struct Simulated {
  std::vector<std::vector<std::vector<double>>> channels;  // [trial][channel][sample]
};

Simulated SimulateChannels(const Dataset& data, const Model& model) {
  Simulated s;
  for (const TrialData& t : data.trials) s.channels.push_back(Resimulate(t, model).channels);
  return s;
}

// BIC of fixed simulated channels seen through a fault at `value`.
double BicThrough(const Dataset& data, const Simulated& sim, const MeasurementModel& m, double value, std::size_t k) {
  std::vector<double> rss(data.table().size(), 0.0);
  std::vector<std::size_t> n(data.table().size(), 0);
  for (std::size_t j = 0; j < data.trials.size(); ++j) {
    const TrialData& t = data.trials[j];
    std::vector<std::vector<double>> s = sim.channels[j];
    m.apply(value, t, s);
    std::vector<double> w(t.samples());
    for (std::size_t c = 0; c < t.channels.size(); ++c) {
      const std::size_t id = t.ids[c];
      WhitenedResidual(data, t, c, s[c], w.data());
      for (double x : w) rss[id] += x * x;
      n[id] += t.observed[c];
    }
  }
  return Bic(rss, n, k, data.Information());
}

}  // namespace

MeasurementModel PoseDelayModel(double start_s) {
  MeasurementModel m;
  m.name = "measurement.pose_delay";
  m.offset = 2.0 * kMaxPoseDelayS;
  m.start = start_s;
  m.lo = kMaxPoseDelayS;
  m.hi = 3.0 * kMaxPoseDelayS;
  m.apply = [](double delay, const TrialData& t, std::vector<std::vector<double>>& s) {
    const auto& ts = t.aligned.t_s;
    const double dt = ts.size() > 1 ? ts[1] - ts[0] : 1e-3;
    const std::vector<ChannelSpec>& table = ChannelTable(t.is_hop());
    for (std::size_t c = 0; c < s.size(); ++c) {
      if (!table[t.ids[c]].pose) continue;
      const std::vector<double> v = s[c];
      for (std::size_t i = 0; i < v.size(); ++i) s[c][i] = CatmullRom(v, static_cast<double>(i) - delay / dt);
    }
  };
  return m;
}

MeasurementModel ChannelGainModel(bool robot, std::size_t channel, double start_gain) {
  MeasurementModel m;
  m.name = std::string("measurement.gain@") + ChannelTable(robot).at(channel).name;
  m.start = start_gain;
  m.lo = 1.0 / (1.01 * kMaxGain);
  m.hi = 1.01 * kMaxGain;
  m.apply = [channel](double gain, const TrialData& t, std::vector<std::vector<double>>& s) {
    for (std::size_t c = 0; c < s.size(); ++c) {
      if (t.ids[c] != channel) continue;
      for (double& x : s[c]) x *= gain;
    }
  };
  return m;
}

std::vector<MeasurementFit> SearchMeasurement(const Dataset& data, const Model& model, const Model& given,
                                              const std::vector<std::string>& names, int* simulations) {
  std::vector<MeasurementFit> out;
  const std::size_t k = names.size();
  auto count = [&](int n) {
    if (simulations) *simulations += n;
  };
  const double dt = StepOf(data);
  std::vector<double> base_rss;
  std::vector<std::size_t> base_n;
  ChannelRss(data, model, &base_rss, &base_n);
  count(1);
  const double base_bic = Bic(base_rss, base_n, k, data.Information());
  auto fit_fault = [&](MeasurementFit m, const Model& start) -> std::optional<MeasurementFit> {
    try {
      m.fit = Recalibrate(data, start, names, {}, &m.model);
    } catch (const std::exception&) {
      return std::nullopt;  // a fault the model cannot be fitted with at all is no explanation
    }
    count(m.fit.evaluations);
    m.estimate = m.fit.values.at(m.model.name);
    m.bic = Bic(m.fit.channel_rss_after, m.fit.channel_count, k + 1, data.Information());
    m.delta_bic = m.bic - base_bic;
    return m;
  };
  // Pose delay: scanned on a grid against a model's simulation seen through each delay (no new simulation), from two
  // starts, the recalibrated model and the model as given (the recalibrated one has bent its bed to mimic part of a
  // delay, and a fit from there can stall in that minimum); from the scan's best point delay and parameters are
  // fitted together.
  {
    std::optional<MeasurementFit> best;
    for (const Model* start : {&model, &given}) {
      const Simulated sim = SimulateChannels(data, *start);
      count(1);
      const MeasurementModel probe = PoseDelayModel(0.0);
      double best_tau = 0.0, best_cost = BicThrough(data, sim, probe, 0.0, k);
      const double zero_cost = best_cost;
      for (double tau = -kMaxPoseDelayS; tau <= kMaxPoseDelayS + 1e-12; tau += dt) {
        const double c = BicThrough(data, sim, probe, tau, k);
        if (c < best_cost) best_cost = c, best_tau = tau;
      }
      // A shift within one sample is the recording's own resolution (the sampled drive against the true one), not
      // a fault.
      if (!(std::abs(best_tau) >= dt && best_cost < zero_cost)) continue;
      MeasurementFit m;
      m.kind = "pose_delay";
      m.model = PoseDelayModel(best_tau);
      auto fitted = fit_fault(std::move(m), *start);
      if (fitted && std::abs(fitted->estimate) >= dt && (!best || fitted->bic < best->bic)) best = std::move(fitted);
    }
    if (best) out.push_back(std::move(*best));
  }
  // Channel gain: the gain that best maps the recalibrated model's channel onto the recorded one (closed form)
  // starts a joint fit of the gain and the parameters.
  {
    const Simulated sim = SimulateChannels(data, model);
    count(1);
    const std::size_t rows = data.table().size();
    std::vector<double> ym(rows, 0.0), mm(rows, 0.0);
    for (std::size_t j = 0; j < data.trials.size(); ++j) {
      const TrialData& t = data.trials[j];
      for (std::size_t c = 0; c < t.channels.size(); ++c) {
        for (std::size_t i = 0; i < t.channels[c].size(); ++i) {
          if (!t.present[c][i]) continue;
          const double m = ModelAtSample(t, c, sim.channels[j][c], i);
          ym[t.ids[c]] += t.channels[c][i] * m;
          mm[t.ids[c]] += m * m;
        }
      }
    }
    for (std::size_t c = 0; c < rows; ++c) {
      if (!(mm[c] > 0.0) || !(ym[c] > 0.0)) continue;
      const double gain = std::clamp(ym[c] / mm[c], 1.0 / kMaxGain, kMaxGain);
      // Where even the recalibrated model's channel needs no gain, a joint fit would not find one either.
      if (std::abs(gain - 1.0) < 0.5 * kMinGainError) continue;
      MeasurementFit m;
      m.kind = "channel_scale";
      m.channel = data.table()[c].name;
      m.model = ChannelGainModel(data.robot, c, gain);
      auto fitted = fit_fault(std::move(m), model);
      if (fitted && std::abs(fitted->estimate - 1.0) >= kMinGainError) out.push_back(std::move(*fitted));
    }
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const MeasurementFit& a, const MeasurementFit& b) { return a.delta_bic < b.delta_bic; });
  return out;
}

}  // namespace granular_hopper::diagnosis
