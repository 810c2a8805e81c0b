#include "granular_hopper/diagnosis/diagnose.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/diagnosis/concealed.h"

namespace granular_hopper::diagnosis {

using core::FormatShort;
using core::InvalidArgument;

void DiagnosisOptions::Validate() const {
  core::RequireIn("diagnosis support_bic", support_bic, core::Interval::Positive());
  core::RequireIn("diagnosis confound_bic", confound_bic, core::Interval::NonNegative());
  core::RequireIn("diagnosis bootstrap", bootstrap, core::Interval{0.0, 10000.0, true, true});
  core::RequireIn("diagnosis window_fraction", window_fraction, core::Interval::OpenClosed(0.0, 1.0));
  if (max_terms < 1) throw InvalidArgument("diagnosis max_terms = 0: expected at least 1");
}

double EstimateNoise(const std::vector<double>& x) {
  if (x.size() < 8) return 0.0;
  std::vector<double> d;
  for (std::size_t i = 3; i < x.size(); ++i) d.push_back(std::abs(x[i] - 3.0 * x[i - 1] + 3.0 * x[i - 2] - x[i - 3]));
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  // White noise of sigma: the third difference has sigma sqrt(20), and the median of |N(0, s)| is 0.6745 s.
  return d[d.size() / 2] / (0.6745 * std::sqrt(20.0));
}

namespace {

std::vector<Resimulation> SimulateAll(const std::vector<AlignedTrial>& trials, const PlateScenario& model) {
  std::vector<Resimulation> out;
  for (const AlignedTrial& a : trials) out.push_back(Resimulate(a, model));
  return out;
}

std::vector<std::vector<double>> RecordedChannels(const AlignedTrial& a) {
  return Channels(a.position_m, a.terrain_N ? &*a.terrain_N : nullptr);
}

std::vector<std::vector<double>> SimulatedChannels(const AlignedTrial& a, const Resimulation& s) {
  return Channels(s.position_m, a.terrain_N ? &s.terrain_N : nullptr);
}

// Per channel: the recordings' noise level, scaled as the fits scale residuals.
std::vector<double> NoiseNrmse(const std::vector<AlignedTrial>& trials, const std::vector<double>& scale) {
  std::vector<double> sum(4, 0.0), count(4, 0.0);
  for (const AlignedTrial& a : trials) {
    const auto rec = RecordedChannels(a);
    for (std::size_t c = 0; c < rec.size(); ++c) {
      const double s = EstimateNoise(rec[c]) * scale[c];
      sum[c] += s * s * static_cast<double>(rec[c].size());
      count[c] += static_cast<double>(rec[c].size());
    }
  }
  std::vector<double> out;
  for (std::size_t c = 0; c < 4; ++c) {
    if (count[c] > 0.0) out.push_back(std::sqrt(sum[c] / count[c]));
  }
  return out;
}

// The noise level over every residual the fits see (channels weighted by their samples).
double TotalNoise(const std::vector<AlignedTrial>& trials, const std::vector<double>& noise) {
  double sum = 0.0, count = 0.0;
  for (const AlignedTrial& a : trials) {
    const std::size_t channels = ChannelNames(a.terrain_N.has_value()).size();
    for (std::size_t c = 0; c < channels; ++c) {
      sum += noise[c] * noise[c] * static_cast<double>(a.t_s.size());
      count += static_cast<double>(a.t_s.size());
    }
  }
  return count > 0.0 ? std::sqrt(sum / count) : 0.0;
}

// A trial carries the mismatch when its residual in the located channel is at least this share of the largest
// trial's [-]; the moving window spans this share of a trial's samples either side [-].
constexpr double kCarryingFraction = 0.5;
constexpr double kWindowHalfWidth = 0.025;

// Held-out predictions and bootstrap refits: their scores are not compared by BIC, and they are most of the work.
const FitSettings kQuick{1e-6, 100, 1};
// A bootstrap refit starts at the full fit, a small step from its resample's optimum; the spread of the draws, not
// their last digits, makes the interval.
const FitSettings kBootstrap{1e-5, 20, 0};

std::vector<AlignedTrial> Without(const std::vector<AlignedTrial>& trials, std::size_t k) {
  std::vector<AlignedTrial> out;
  for (std::size_t i = 0; i < trials.size(); ++i) {
    if (i != k) out.push_back(trials[i]);
  }
  return out;
}

// Leave one trial out: each trial predicted by the family's fit to the others, starting from `start(fold)`; the
// held-out NRMSE pools the squared residuals of every prediction.
struct Heldout {
  double nrmse = std::numeric_limits<double>::quiet_NaN();
  std::vector<PlateScenario> models;
  int simulations = 0;
};

template <typename Start>
Heldout LeaveOneOut(const std::vector<AlignedTrial>& trials, const std::vector<std::string>& names,
                    const std::vector<double>& scale, const Start& start) {
  Heldout h;
  if (trials.size() < 2) return h;
  double ss = 0.0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < trials.size(); ++k) {
    const std::vector<AlignedTrial> train = Without(trials, k);
    const Recalibration fit = Recalibrate(train, start(k), names, scale, kQuick);
    h.simulations += fit.evaluations;
    h.models.push_back(fit.scenario);
    const std::vector<AlignedTrial> test{trials[k]};
    const double e = ScaledNrmse(test, fit.scenario, scale);
    const std::size_t m = ResidualCount(test);
    ss += e * e * static_cast<double>(m);
    n += m;
  }
  h.nrmse = std::sqrt(ss / static_cast<double>(n));
  return h;
}

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

// Bootstrap over trials: the term's parameters refitted to resamples (with replacement) of the trials.
std::map<std::string, std::pair<double, double>> BootstrapCi(const std::vector<AlignedTrial>& trials,
                                                             const PlateScenario& fitted,
                                                             const std::vector<std::string>& names,
                                                             const std::vector<std::string>& report,
                                                             const std::vector<double>& scale, int resamples,
                                                             unsigned seed, int* simulations) {
  std::map<std::string, std::pair<double, double>> ci;
  if (resamples <= 0) return ci;
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, trials.size() - 1);
  std::map<std::string, std::vector<double>> draws;
  for (int b = 0; b < resamples; ++b) {
    std::vector<AlignedTrial> sample;
    for (std::size_t i = 0; i < trials.size(); ++i) sample.push_back(trials[pick(rng)]);
    const Recalibration fit = Recalibrate(sample, fitted, names, scale, kBootstrap);
    *simulations += fit.evaluations;
    for (const std::string& p : report) draws[p].push_back(fit.values.at(p));
  }
  for (const auto& [p, v] : draws) ci[p] = {Percentile(v, 0.025), Percentile(v, 0.975)};
  return ci;
}

// The drive's peak force and duration of a recorded trial (for proposing a trial of the same kind).
std::pair<double, double> DriveOf(const AlignedTrial& a) {
  double peak = 0.0, end = 0.0;
  for (std::size_t i = 0; i < a.t_s.size(); ++i) {
    const double f = a.command_N[i].norm();
    peak = std::max(peak, f);
    if (f > 0.0) end = a.t_s[i];
  }
  return {peak, end};
}

// Depth and slip of a model under a half-sine drive, every millisecond (a noise-free recording of it).
std::pair<std::vector<double>, std::vector<double>> Predict(const PlateScenario& model, const TrialDesign& design) {
  RecordOptions o;
  o.pre_samples = 0;
  o.post_drive_s = model.simulation.post_drive_s;
  const PlateRecording r = SimulateRecording(model, design, o, "prediction");
  const auto c = Channels(r.position_m.v, nullptr);
  return {c[0], c[1]};
}

double RmsDifference(const std::vector<double>& a, const std::vector<double>& b) {
  double ss = 0.0;
  const std::size_t n = std::min(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i) ss += (a[i] - b[i]) * (a[i] - b[i]);
  return n ? std::sqrt(ss / static_cast<double>(n)) : 0.0;
}

// Over angles and scaled drives like the recorded ones: the design on which two fitted models differ most,
// measured against the recorded noise (or the channel's range when the recordings carry no measurable noise).
SeparatingTrial Separate(const std::vector<AlignedTrial>& trials, const PlateScenario& a, const PlateScenario& b,
                         const std::vector<double>& noise_nrmse, const std::vector<double>& scale) {
  double f0 = 0.0, t0 = 0.0;
  for (const AlignedTrial& t : trials) {
    const auto [f, e] = DriveOf(t);
    f0 = std::max(f0, f);
    t0 = std::max(t0, e);
  }
  // Differences in noise units when the recordings are noisy, else in units of the channel's range [m].
  const double sd = noise_nrmse[0] > 0.0 ? noise_nrmse[0] / scale[0] : 1.0 / scale[0];
  const double ss = noise_nrmse[1] > 0.0 ? noise_nrmse[1] / scale[1] : 1.0 / scale[1];
  SeparatingTrial best;
  double best_score = -1.0;
  for (double angle : {90.0, 75.0, 60.0, 45.0, 30.0, 15.0}) {
    for (double ff : {0.5, 1.0, 2.0}) {
      for (double tf : {0.5, 1.0, 2.0}) {
        try {
          const TrialDesign design{angle, ff * f0, tf * t0};
          const auto pa = Predict(a, design);
          const auto pb = Predict(b, design);
          const double dd = RmsDifference(pa.first, pb.first), ds = RmsDifference(pa.second, pb.second);
          const double score = std::max(dd / sd, ds / ss);
          if (score > best_score) {
            best_score = score;
            best = {angle, ff * f0, tf * t0, dd, ds, noise_nrmse[0] > 0.0 ? score : 0.0};
          }
        } catch (const std::exception&) {
          // A design the models refuse (too deep, unstable) is no proposal.
        }
      }
    }
  }
  return best;
}

}  // namespace

Mismatch Locate(const std::vector<AlignedTrial>& trials, const std::vector<Resimulation>& sims,
                double window_fraction) {
  const std::vector<double> scale = ChannelScales(trials);
  const std::vector<std::string> names = ChannelNames(true);
  auto index = [&](const std::string& channel) {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), channel) - names.begin());
  };
  Mismatch m;
  // Scaled sum of squares per channel x phase over trials, and per trial x channel, from each trial's residuals.
  std::map<std::pair<std::size_t, core::HopPhase>, double> cell;
  std::vector<std::vector<double>> per_trial(trials.size(), std::vector<double>(names.size(), 0.0));
  double total = 0.0;
  for (std::size_t k = 0; k < trials.size(); ++k) {
    m.residuals.push_back(ResidualsByPhase(trials[k], sims[k]));
    for (const Residual& r : m.residuals.back()) {
      const std::size_t c = index(r.channel);
      const double ss = std::pow(scale[c] * r.rms, 2) * static_cast<double>(r.samples);
      cell[{c, r.phase}] += ss;
      per_trial[k][c] += ss;
      total += ss;
    }
  }
  if (cell.empty()) return m;
  const auto worst =
      std::max_element(cell.begin(), cell.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
  const std::size_t c = worst->first.first;
  m.channel = names[c];
  m.phase = worst->first.second;
  m.share = total > 0.0 ? worst->second / total : 0.0;
  double largest = 0.0;
  for (const auto& t : per_trial) largest = std::max(largest, t[c]);
  std::vector<std::size_t> carrying;
  for (std::size_t k = 0; k < trials.size(); ++k) {
    m.by_trial.push_back({trials[k].source, DriveAngle(trials[k]) * 180.0 / M_PI,
                          std::sqrt(per_trial[k][c] / static_cast<double>(trials[k].t_s.size()))});
    if (per_trial[k][c] >= kCarryingFraction * largest && largest > 0.0) {
      m.trials.push_back(trials[k].source);
      carrying.push_back(k);
    }
  }
  // The window: the moving mean square of the residual over the carrying trials (aligned grids share t = 0, so a
  // sample index is a time), its peak within the phase, and the contiguous stretch around it above window_fraction
  // of that peak. Prefix sums make each moving mean one subtraction.
  std::vector<double> ms, t;
  std::vector<bool> in_phase;
  for (std::size_t k : carrying) {
    const auto rec = RecordedChannels(trials[k]);
    const auto sim = SimulatedChannels(trials[k], sims[k]);
    const std::size_t n = rec[c].size();
    std::vector<double> prefix(n + 1, 0.0);
    for (std::size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + std::pow(scale[c] * (rec[c][i] - sim[c][i]), 2);
    if (ms.size() < n) {
      ms.resize(n, 0.0);
      t.resize(n, 0.0);
      in_phase.resize(n, false);
    }
    const auto half = std::max<std::size_t>(1, static_cast<std::size_t>(kWindowHalfWidth * static_cast<double>(n)));
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t lo = i > half ? i - half : 0, hi = std::min(n - 1, i + half);
      ms[i] += (prefix[hi + 1] - prefix[lo]) / static_cast<double>(hi - lo + 1);
      t[i] = trials[k].t_s[i];
      if (sims[k].phase[i] == m.phase) in_phase[i] = true;
    }
  }
  std::size_t peak = 0;
  bool found = false;
  for (std::size_t i = 0; i < ms.size(); ++i) {
    if (in_phase[i] && (!found || ms[i] > ms[peak])) {
      peak = i;
      found = true;
    }
  }
  if (!found) return m;
  std::size_t lo = peak, hi = peak;
  while (lo > 0 && ms[lo - 1] >= window_fraction * ms[peak]) --lo;
  while (hi + 1 < ms.size() && ms[hi + 1] >= window_fraction * ms[peak]) ++hi;
  m.t_start_s = t[lo];
  m.t_end_s = t[hi];
  return m;
}

Diagnosis Diagnose(const std::vector<AlignedTrial>& trials, const PlateScenario& model, const DiagnosisOptions& options,
                   const Progress& progress) {
  options.Validate();
  if (trials.empty()) throw InvalidArgument("diagnosis needs at least one recorded trial");
  Diagnosis d;
  d.baseline_model = model;
  d.channels = ChannelNames(true);
  const std::vector<std::string> existing = options.existing.empty() ? FittableRomParameters(model) : options.existing;
  if (existing.empty()) throw InvalidArgument("the model enables no law with a parameter to recalibrate");
  const std::vector<double> scale = ChannelScales(trials);
  d.noise_nrmse = NoiseNrmse(trials, scale);
  d.channels.resize(d.noise_nrmse.size());
  const double noise = TotalNoise(trials, d.noise_nrmse);
  auto say = [&](const std::string& line) {
    d.reasoning.push_back(line);
    if (progress) progress(line);
  };

  // Baseline, then the existing parameters re-fitted.
  if (progress)
    progress("recalibrating " + std::to_string(existing.size()) + " parameters on " + std::to_string(trials.size()) +
             " trials");
  const Recalibration recal = Recalibrate(trials, model, existing, scale);
  d.simulations += recal.evaluations;
  d.recalibrated = recal.values;
  d.recalibrated_model = recal.scenario;
  d.baseline.train_nrmse = recal.nrmse_before;
  d.baseline.heldout_nrmse = trials.size() > 1 ? recal.nrmse_before : d.baseline.heldout_nrmse;  // nothing fitted
  d.recalibrated_fit.train_nrmse = recal.nrmse_after;
  const double bic_baseline = Bic(recal.channel_rss_before, recal.channel_count, 0);
  const double bic_recal = Bic(recal.channel_rss_after, recal.channel_count, existing.size());
  d.delta_bic_recalibrated = bic_recal - bic_baseline;
  say("baseline NRMSE " + FormatShort(recal.nrmse_before) + " (noise level " + FormatShort(noise) +
      "); recalibrating " + std::to_string(existing.size()) + " parameters gives " + FormatShort(recal.nrmse_after) +
      ", delta BIC " + FormatShort(d.delta_bic_recalibrated));
  if (progress) progress("leave-one-trial-out: recalibrated model");
  const Heldout recal_out =
      LeaveOneOut(trials, existing, scale, [&](std::size_t) -> const PlateScenario& { return model; });
  d.simulations += recal_out.simulations;
  d.recalibrated_fit.heldout_nrmse = recal_out.nrmse;
  d.heldout_recalibrated = recal_out.models;

  // Terms added one after another while each is supported by BIC and does not predict held-out trials worse. The
  // first round's fits start from the model as given, not from its recalibration: without the missing term, a
  // recalibration can drive parameters to the ends of their range to mimic it, and a fit from there stalls. Later
  // rounds start from the model with the terms found so far.
  PlateScenario current = model;
  std::vector<std::string> names = existing;
  double current_bic = bic_recal;
  FitScore current_score = d.recalibrated_fit;
  std::vector<PlateScenario> current_heldout(trials.size(), model);
  for (std::size_t round = 0; round < options.max_terms; ++round) {
    // Once a term has taken the residual down to the recordings' own noise there is nothing left to explain (the
    // first round always runs: an effect can hide below the noise of single samples and still be found).
    if (round > 0 && noise > 0.0 && current_score.train_nrmse < 1.02 * noise) {
      say("the remaining residual (" + FormatShort(current_score.train_nrmse) + ") is at the noise level (" +
          FormatShort(noise) + "): no further term tried");
      break;
    }
    const std::vector<TermFit> round_fits =
        SearchTerms(trials, current, names, current_bic, scale, progress, &d.simulations);
    if (round == 0) d.candidates = round_fits;
    if (round_fits.empty()) {
      say("no candidate term is left to try");
      break;
    }
    const TermFit& best = round_fits.front();
    if (!(best.delta_bic < -options.support_bic)) {
      say("best candidate " + best.term + ": delta BIC " + FormatShort(best.delta_bic) + ", not below -" +
          FormatShort(options.support_bic) + ": no term supported");
      break;
    }
    // Another supported term that fits as well: these trials cannot tell them apart.
    std::vector<const TermFit*> rivals;
    for (std::size_t i = 1; i < round_fits.size(); ++i) {
      const TermFit& c = round_fits[i];
      if (c.delta_bic < -options.support_bic && c.delta_bic - best.delta_bic < options.confound_bic)
        rivals.push_back(&c);
    }
    if (!rivals.empty()) {
      d.verdict = "confounded";
      d.confounded_with.push_back(best.term);
      for (const TermFit* r : rivals) d.confounded_with.push_back(r->term);
      d.separating_trial = Separate(trials, best.full.scenario, rivals.front()->full.scenario, d.noise_nrmse, scale);
      say(best.term + " (delta BIC " + FormatShort(best.delta_bic) + ") and " + rivals.front()->term + " (" +
          FormatShort(rivals.front()->delta_bic) + ") fit these trials equally well (within " +
          FormatShort(options.confound_bic) + "); a trial at " + FormatShort(d.separating_trial.angle_deg) + " deg, " +
          FormatShort(d.separating_trial.f_max_N) + " N over " + FormatShort(d.separating_trial.t_end_s) +
          " s would separate them");
      break;
    }
    const std::vector<std::string> with = FittedWith(names, best.candidate);
    if (progress) progress("leave-one-trial-out: with " + best.term);
    const Heldout out =
        LeaveOneOut(trials, with, scale, [&](std::size_t k) { return WithTerm(current_heldout[k], best.candidate); });
    d.simulations += out.simulations;
    // Held out, the term must predict better. (With one trial per drive angle, a friction-table node is unseen in
    // the fold that drops its trial, and the check cannot confirm angle dependence: record two trials per angle.)
    if (!std::isnan(out.nrmse) && !(out.nrmse < current_score.heldout_nrmse)) {
      say(best.term + " is supported by BIC (" + FormatShort(best.delta_bic) +
          ") but does not predict held-out trials better (" + FormatShort(out.nrmse) + " against " +
          FormatShort(current_score.heldout_nrmse) + "): not added");
      break;
    }
    MissingTerm mt;
    mt.term = best.term;
    mt.parameters = best.parameters;
    mt.delta_bic = best.delta_bic;
    if (progress && options.bootstrap > 0)
      progress("bootstrap: " + std::to_string(options.bootstrap) + " resamples for " + best.term);
    // Resamples of one or two trials are one or two distinct sets: no interval worth the name.
    if (trials.size() < 3 && options.bootstrap > 0)
      say("no bootstrap interval for " + best.term + ": it needs at least 3 trials");
    if (trials.size() >= 3)
      mt.ci95 = BootstrapCi(trials, best.full.scenario, with, best.candidate.params, scale, options.bootstrap,
                            options.seed + static_cast<unsigned>(round), &d.simulations);
    say("added " + mt.term + ": delta BIC " + FormatShort(mt.delta_bic) + ", NRMSE " +
        FormatShort(current_score.train_nrmse) + " -> " + FormatShort(best.nrmse) + ", held out " +
        FormatShort(current_score.heldout_nrmse) + " -> " + FormatShort(out.nrmse));
    d.missing_physics.push_back(mt);
    current = best.full.scenario;
    names = with;
    current_bic = best.bic;
    current_score = {best.nrmse, out.nrmse};
    current_heldout = out.models;
  }

  d.final_model = d.missing_physics.empty() ? d.recalibrated_model : current;
  d.augmented = current_score;
  d.heldout_final = d.missing_physics.empty() ? recal_out.models : current_heldout;
  if (d.verdict.empty()) {
    if (!d.missing_physics.empty()) {
      d.verdict = "missing_physics";
    } else if (d.delta_bic_recalibrated < -options.support_bic) {
      d.verdict = "parameters_only";
    } else {
      d.verdict = "consistent";
    }
  }
  // The mismatch the verdict is about: what recalibration leaves when physics is missing, else the model as given.
  const bool after_recal = d.verdict == "missing_physics" || d.verdict == "confounded";
  d.mismatch = Locate(trials, SimulateAll(trials, after_recal ? d.recalibrated_model : model), options.window_fraction);
  say("verdict: " + d.verdict);
  return d;
}

}  // namespace granular_hopper::diagnosis
