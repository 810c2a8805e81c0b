#include "granular_hopper/diagnosis/residual_test.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "granular_hopper/diagnosis/candidates.h"

namespace granular_hopper::diagnosis {

double ChiSquareUpperTail(double x, double k) {
  if (!(k > 0.0)) return 1.0;
  if (!(x > 0.0)) return 1.0;
  // Wilson-Hilferty: (x/k)^(1/3) is nearly normal with mean 1 - 2/(9k) and variance 2/(9k).
  const double v = 2.0 / (9.0 * k);
  const double z = (std::cbrt(x / k) - (1.0 - v)) / std::sqrt(v);
  return 0.5 * std::erfc(z / std::sqrt(2.0));
}

namespace {

struct Accumulator {
  std::size_t n = 0;
  double sum_sq = 0.0, sum_sq_raw = 0.0, sigma_sq = 0.0;  // in noise units; raw in channel units; noise^2 sum
  double q = 0.0, dof = 0.0;
  double t_start = 0.0, t_end = 0.0;
  std::vector<std::pair<std::string, double>> trial_size;  // per trial: its own size
  std::vector<std::pair<double, double>> excess;           // (t, moving mean excess) for the window
};

// Ljung-Box Q of the normalized residual u over lags 1..L (not de-meaned: a bias is a model error, not noise). Against
// a noise model with a reference autocorrelation (the recorded noise through its own whitening filter), each lag's
// departure from that reference, over the variance of the difference of the two estimates: the plain Ljung-Box Q for
// a white model.
double LjungBox(const std::vector<double>& u, int lags, double* dof, const NoiseModel& noise) {
  const std::size_t n = u.size();
  const int L = std::min<int>(lags, static_cast<int>(n / 4));
  *dof = std::max(0, L);
  if (L < 1) return 0.0;
  double c0 = 0.0;
  for (double x : u) c0 += x * x;
  if (!(c0 > 0.0)) return 0.0;
  const double nn = static_cast<double>(n);
  double q = 0.0;
  for (int k = 1; k <= L; ++k) {
    double ck = 0.0;
    for (std::size_t i = static_cast<std::size_t>(k); i < n; ++i) ck += u[i] * u[i - k];
    const auto lag = static_cast<std::size_t>(k);
    const double ref = lag <= noise.reference_acf.size() ? noise.reference_acf[lag - 1] : 0.0;
    const double r = ck / c0 - ref;
    const double var =
        (nn - static_cast<double>(k)) / (nn * (nn + 2.0)) +
        (noise.reference_samples > 0.0 && lag <= noise.reference_acf.size() ? 1.0 / noise.reference_samples : 0.0);
    q += r * r / var;
  }
  return q;
}

double SizeOf(double mean_square) { return std::sqrt(std::max(0.0, mean_square - 1.0)); }

}  // namespace

ResidualTest TestResiduals(const Dataset& data, const std::vector<Resimulation>& sims,
                           const ResidualTestOptions& options, const MeasurementModel* fault, double value) {
  std::map<std::pair<std::size_t, Phase>, Accumulator> cells;
  ResidualTest out;
  double total_sq = 0.0;
  std::size_t total_n = 0;
  for (std::size_t k = 0; k < data.trials.size(); ++k) {
    const TrialData& t = data.trials[k];
    auto sim = sims[k].channels;
    if (fault) fault->apply(value, t, sim);
    std::vector<double> w(t.samples());
    for (std::size_t c = 0; c < t.channels.size(); ++c) {
      // The noise a residual is measured against: the trial's own, but never below the resolution a re-simulation
      // reproduces a recording to (a noise-free recording is not a "significant" 1e-4 mismatch).
      const double sigma = std::max(t.noise[c], kResolution / data.scale[t.ids[c]]);
      // The residual at the recorded samples, whitened by the channel's noise model (scaled as the fits see it).
      WhitenedResidual(data, t, c, sim[c], w.data());
      const double per = 1.0 / (data.scale[t.ids[c]] * sigma);
      // Split the trial's samples by the recording's phase; each contiguous run is one series for the whiteness test.
      std::map<Phase, std::vector<std::size_t>> runs;
      for (std::size_t i = 0; i < t.samples(); ++i) {
        if (t.present[c][i]) runs[t.phase[i]].push_back(i);
      }
      for (const auto& [phase, idx] : runs) {
        Accumulator& a = cells[{t.ids[c], phase}];
        std::vector<double> u;
        u.reserve(idx.size());
        for (std::size_t i : idx) u.push_back(w[i] * per);
        double ss = 0.0;
        for (double x : u) ss += x * x;
        if (a.n == 0) {
          a.t_start = t.aligned.t_s[idx.front()];
          a.t_end = t.aligned.t_s[idx.back()];
        }
        a.t_start = std::min(a.t_start, t.aligned.t_s[idx.front()]);
        a.t_end = std::max(a.t_end, t.aligned.t_s[idx.back()]);
        a.n += u.size();
        a.sum_sq += ss;
        a.sum_sq_raw += ss * sigma * sigma;
        a.sigma_sq += sigma * sigma * static_cast<double>(u.size());
        double dof = 0.0;
        a.q += LjungBox(u, options.max_lag, &dof, data.noise_model[t.ids[c]]);
        a.dof += dof;
        a.trial_size.push_back({t.source(), SizeOf(u.empty() ? 0.0 : ss / static_cast<double>(u.size()))});
        // The moving mean of u^2 - 1 over about a tenth of the phase: where the excess concentrates.
        const std::size_t half = std::max<std::size_t>(2, u.size() / 20);
        std::vector<double> prefix(u.size() + 1, 0.0);
        for (std::size_t i = 0; i < u.size(); ++i) prefix[i + 1] = prefix[i] + u[i] * u[i] - 1.0;
        for (std::size_t i = 0; i < u.size(); ++i) {
          const std::size_t lo = i > half ? i - half : 0, hi = std::min(u.size() - 1, i + half);
          a.excess.push_back({t.aligned.t_s[idx[i]], (prefix[hi + 1] - prefix[lo]) / static_cast<double>(hi - lo + 1)});
        }
        total_sq += ss;
        total_n += u.size();
      }
    }
  }
  out.size_overall = total_n ? std::sqrt(total_sq / static_cast<double>(total_n)) : 0.0;
  double worst_size = -1.0;
  for (auto& [key, a] : cells) {
    if (a.n < options.min_samples) continue;
    CellTest cell;
    cell.channel = data.table()[key.first].name;
    cell.phase = key.second;
    cell.samples = a.n;
    cell.rms = std::sqrt(a.sum_sq_raw / static_cast<double>(a.n));
    cell.noise = std::sqrt(a.sigma_sq / static_cast<double>(a.n));
    cell.size = SizeOf(a.sum_sq / static_cast<double>(a.n));
    cell.ljung_box_q = a.q;
    cell.ljung_box_dof = a.dof;
    cell.p_value = ChiSquareUpperTail(a.q, a.dof);
    // Noise is both small and white. Either alone is not enough: a noise level misjudged by 20 % makes white noise
    // look "large", and over a thousand samples a systematic part far below the noise is already "not white".
    cell.passes =
        !(cell.size > options.size_tolerance && cell.p_value < options.alpha) && !(cell.size > options.gross_size);
    cell.t_start_s = a.t_start;
    cell.t_end_s = a.t_end;
    if (!cell.passes) {
      for (const auto& [source, size] : a.trial_size) {
        if (size > options.size_tolerance) cell.trials.push_back(source);
      }
      // The window: the stretch around the largest moving excess where it stays above half of that.
      std::sort(a.excess.begin(), a.excess.end());
      std::vector<double> t, e;
      for (const auto& [ti, ei] : a.excess) {
        if (!t.empty() && ti == t.back()) {
          e.back() = std::max(e.back(), ei);
        } else {
          t.push_back(ti);
          e.push_back(ei);
        }
      }
      const std::size_t peak = static_cast<std::size_t>(std::max_element(e.begin(), e.end()) - e.begin());
      std::size_t lo = peak, hi = peak;
      while (lo > 0 && e[lo - 1] >= 0.5 * e[peak]) --lo;
      while (hi + 1 < e.size() && e[hi + 1] >= 0.5 * e[peak]) ++hi;
      cell.t_start_s = t[lo];
      cell.t_end_s = t[hi];
      out.passes = false;
      if (cell.size > worst_size) {
        worst_size = cell.size;
        out.worst = static_cast<int>(out.cells.size());
      }
    }
    out.cells.push_back(cell);
  }
  return out;
}

}  // namespace granular_hopper::diagnosis
