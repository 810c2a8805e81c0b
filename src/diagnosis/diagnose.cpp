#include "granular_hopper/diagnosis/diagnose.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/diagnosis/concealed.h"
#include "granular_hopper/robot/hop.h"

namespace granular_hopper::diagnosis {

using core::FormatShort;
using core::InvalidArgument;

void DiagnosisOptions::Validate() const {
  core::RequireIn("diagnosis support_bic", support_bic, core::Interval::Positive());
  core::RequireIn("diagnosis confound_bic", confound_bic, core::Interval::NonNegative());
  core::RequireIn("diagnosis bootstrap", bootstrap, core::Interval::Closed(0.0, 10000.0));  // 0: no intervals
  core::RequireIn("diagnosis window_fraction", window_fraction, core::Interval::OpenClosed(0.0, 1.0));
  if (max_terms < 1) throw InvalidArgument("diagnosis max_terms = 0: expected at least 1");
  core::RequireIn("diagnosis min_explained_excess", min_explained_excess, core::Interval::Closed(0.0, 1.0));
  core::RequireIn("diagnosis suspect_factor", suspect_factor, core::Interval{1.0, 1e6, true, false});
  core::RequireIn("residual test size_tolerance", residual_test.size_tolerance, core::Interval::Positive());
  core::RequireIn("residual test gross_size", residual_test.gross_size,
                  core::Interval{residual_test.size_tolerance, 1e6, true, true});
  core::RequireIn("residual test alpha", residual_test.alpha, core::Interval::OpenClosed(0.0, 0.5));
  core::RequireIn("discovery inclusion", discovery.inclusion, core::Interval::OpenClosed(0.0, 1.0));
}

namespace {

std::vector<Resimulation> SimulateAll(const Dataset& data, const Model& model) {
  std::vector<Resimulation> out(data.trials.size());
  std::vector<std::exception_ptr> failure(data.trials.size());
#pragma omp parallel for schedule(dynamic)
  for (std::size_t k = 0; k < data.trials.size(); ++k) {
    try {
      out[k] = Resimulate(data.trials[k], model);
    } catch (...) {
      failure[k] = std::current_exception();
    }
  }
  for (const auto& f : failure) {
    if (f) std::rethrow_exception(f);
  }
  return out;
}

// A trial carries the mismatch when its residual in the located channel is at least this share of the largest
// trial's [-]; the moving window spans this share of a trial's samples either side [-].
constexpr double kCarryingFraction = 0.5;
constexpr double kWindowHalfWidth = 0.025;

// Held-out predictions and bootstrap refits: their scores are not compared by BIC, and they are most of the work.
const FitSettings kQuick{1e-6, 100, 0, false};
// A fold's further starts only need to show whether they lead to a lower minimum than the full fit's start.
const FitSettings kOtherStart{1e-5, 12, 0, false};
// A bootstrap refit starts at the full fit, a small step from its resample's optimum; the spread of the draws, not
// their last digits, makes the interval.
const FitSettings kBootstrap{1e-5, 20, 0, false};

// Leave one trial out: each trial predicted by the family's fit to the others. Each fold is fitted from every start
// the caller gives (the full fit first: a fold's optimum lies near it, and a fold started far away can stall short
// of it) and keeps the fit with the lowest cost on its training trials.
struct Heldout {
  double nrmse = std::numeric_limits<double>::quiet_NaN();
  std::vector<Model> models;
  std::vector<double> trial_ss;      // per held-out trial: its sum of squared scaled residuals
  std::vector<std::size_t> trial_n;  // and their count
  int simulations = 0;
};

template <typename Starts>
Heldout LeaveOneOut(const Dataset& data, const std::vector<std::string>& names, const Starts& starts) {
  Heldout h;
  if (data.size() < 2) return h;
  double ss = 0.0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < data.size(); ++k) {
    const Dataset train = data.Without(k);
    Recalibration best;
    bool have = false;
    const std::vector<Model> from = starts(k);
    for (std::size_t i = 0; i < from.size(); ++i) {
      const Model& start = from[i];
      try {
        Recalibration fit = Recalibrate(train, start, names, i == 0 ? kQuick : kOtherStart);
        h.simulations += fit.evaluations;
        if (!have || fit.cost_after < best.cost_after) {
          best = std::move(fit);
          have = true;
        }
      } catch (const std::exception&) {
        // A start the fold's model refuses is no start; the others still are.
      }
    }
    if (!have)
      throw core::SimulationError("leave-one-out: no start could be fitted without trial " + data.trials[k].source());
    h.models.push_back(best.scenario);
    const Dataset test = data.Subset({k});
    const double e = ScaledNrmse(test, best.scenario);
    const std::size_t m = test.ResidualCount();
    h.trial_ss.push_back(e * e * static_cast<double>(m));
    h.trial_n.push_back(m);
    ss += h.trial_ss.back();
    n += m;
  }
  h.nrmse = std::sqrt(ss / static_cast<double>(n));
  return h;
}

// Resamples for the spread of a held-out gain: re-scoring only, no fits.
constexpr int kGainResamples = 200;

// The bootstrap spread (sd over resamples of the trials) of the pooled held-out NRMSE gain from `before` to `after`.
double GainSpread(const Heldout& before, const Heldout& after, unsigned seed) {
  const std::size_t K = before.trial_ss.size();
  if (K < 3 || after.trial_ss.size() != K) return 0.0;
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, K - 1);
  std::vector<double> gains;
  for (int b = 0; b < kGainResamples; ++b) {
    double sb = 0.0, sa = 0.0, n = 0.0;
    for (std::size_t i = 0; i < K; ++i) {
      const std::size_t k = pick(rng);
      sb += before.trial_ss[k];
      sa += after.trial_ss[k];
      n += static_cast<double>(before.trial_n[k]);
    }
    gains.push_back(std::sqrt(sb / n) - std::sqrt(sa / n));
  }
  double mean = 0.0, var = 0.0;
  for (double g : gains) mean += g / static_cast<double>(gains.size());
  for (double g : gains) var += (g - mean) * (g - mean) / static_cast<double>(gains.size() - 1);
  return std::sqrt(var);
}

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

// Bootstrap over trials: the term's parameters refitted to resamples (with replacement) of the trials.
std::map<std::string, std::pair<double, double>> BootstrapCi(const Dataset& data, const Model& fitted,
                                                             const std::vector<std::string>& names,
                                                             const std::vector<std::string>& report, int resamples,
                                                             unsigned seed, int* simulations) {
  std::map<std::string, std::pair<double, double>> ci;
  if (resamples <= 0) return ci;
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, data.size() - 1);
  std::map<std::string, std::vector<double>> draws;
  for (int b = 0; b < resamples; ++b) {
    std::vector<std::size_t> sample;
    for (std::size_t i = 0; i < data.size(); ++i) sample.push_back(pick(rng));
    try {
      const Recalibration fit = Recalibrate(data.Subset(sample), fitted, names, kBootstrap);
      *simulations += fit.evaluations;
      for (const std::string& p : report) draws[p].push_back(fit.values.at(p));
    } catch (const std::exception&) {
      // A resample the model cannot be fitted to adds no draw.
    }
  }
  for (const auto& [p, v] : draws) {
    if (!v.empty()) ci[p] = {Percentile(v, 0.025), Percentile(v, 0.975)};
  }
  return ci;
}

// The first two channels of a model's noise-free recording of a design, every millisecond: depth and slip under a
// half-sine drive; a hop's body x and height.
std::pair<std::vector<double>, std::vector<double>> Predict(const Model& model, const TrialDesign& design) {
  RecordOptions o;
  if (model.IsRobot()) {
    o.pre_samples = 1;
    o.with_foot = false;
    const auto hop = AlignHops(SimulateHopRecording(model.robot(), design, o, "prediction"), 1e-3).front().hop;
    const auto c = HopChannels(*hop);
    return {c[0], c[1]};
  }
  o.pre_samples = 0;
  o.post_drive_s = model.plate().simulation.post_drive_s;
  const PlateRecording r = SimulateRecording(model.plate(), design, o, "prediction");
  const auto c = Channels(r.position_m.v, nullptr);
  return {c[0], c[1]};
}

// A robot model's peak drive force along the leg and its stance time on a design without commands.
std::pair<double, double> LegForceAndStance(const Model& model, const TrialDesign& design) {
  const RobotScenario& sc = model.robot();
  robot::HopperDynamics r(robot::HopperDynamics::WithStableStep(model.robot_params()));
  const bool profile = sc.drive == "profile";
  robot::Hop hop(r, core::DegToRad(design.angle_deg),
                 profile ? robot::LegDrive::kForceProfile : robot::LegDrive::kSpring,
                 profile ? std::optional(core::KickoffProfile::HalfSine(design.f_max_N, design.t_end_s,
                                                                        core::DegToRad(design.angle_deg)))
                         : std::nullopt,
                 sc.hop);
  double force = 0.0;
  while (!hop.Done() && hop.phase() == robot::RobotPhase::kStance) {
    hop.Step();
    force = std::max(force, std::abs(r.LegForce()));
  }
  return {force, r.state().t_s};
}

double RmsDifference(const std::vector<double>& a, const std::vector<double>& b) {
  double ss = 0.0;
  const std::size_t n = std::min(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i) ss += (a[i] - b[i]) * (a[i] - b[i]);
  return n ? std::sqrt(ss / static_cast<double>(n)) : 0.0;
}

// Over angles and scaled drives like the recorded ones: the design on which two fitted models differ most,
// measured against the recorded noise (or the channel's range when the recordings carry no measurable noise).
SeparatingTrial Separate(const Dataset& data, const Model& a, const Model& b) {
  double f0 = 0.0, t0 = 0.0;
  for (const TrialData& t : data.trials) {
    f0 = std::max(f0, t.peak_force_N);
    t0 = std::max(t0, t.drive_end_s);
  }
  const std::vector<double>& noise = data.noise_nrmse;
  const std::vector<double>& scale = data.scale;
  // Differences in noise units when the recordings are noisy, else in units of the channel's range [m].
  const double sd = noise[0] > 0.0 ? noise[0] / scale[0] : 1.0 / scale[0];
  const double ss = noise[1] > 0.0 ? noise[1] / scale[1] : 1.0 / scale[1];
  SeparatingTrial best;
  double best_score = -1.0;
  // A spring-released hop has no drive to scale: the kick-off angle is the design (15 deg is no hop).
  const bool spring = data.robot && !(f0 > 0.0);
  const std::vector<double> scales = spring ? std::vector<double>{1.0} : std::vector<double>{0.5, 1.0, 2.0};
  const std::vector<double> angles = data.robot ? std::vector<double>{85.0, 75.0, 60.0, 45.0, 30.0}
                                                : std::vector<double>{90.0, 75.0, 60.0, 45.0, 30.0, 15.0};
  std::vector<TrialDesign> designs;
  for (double angle : angles) {
    for (double ff : scales) {
      for (double tf : scales) designs.push_back({angle, ff * f0, tf * t0});
    }
  }
  // Two robot models can differ only where their leg is loaded again: a hop whose controller pulls the leg in for a
  // while, harder than the drive pushes it, is a design too.
  if (data.robot) {
    try {
      const auto [force, stance] = LegForceAndStance(a, designs.front());
      for (double angle : angles) {
        for (double c : {1.1, 1.5}) {
          for (const auto& [from, to] : {std::pair{0.0, 0.4}, std::pair{0.2, 0.6}})
            designs.push_back({angle, f0, t0, -c * force, from * stance, to * stance});
        }
      }
    } catch (const std::exception&) {
      // A model that cannot hop at the first angle proposes no commanded hop.
    }
  }
  for (const TrialDesign& design : designs) {
    try {
      const auto pa = Predict(a, design);
      const auto pb = Predict(b, design);
      const double dd = RmsDifference(pa.first, pb.first), ds = RmsDifference(pa.second, pb.second);
      const double score = std::max(dd / sd, ds / ss);
      if (score > best_score) {
        best_score = score;
        best = {design.angle_deg,
                design.f_max_N,
                design.t_end_s,
                design.command_N,
                design.command_start_s,
                design.command_end_s,
                dd,
                ds,
                noise[0] > 0.0 ? score : 0.0};
      }
    } catch (const std::exception&) {
      // A design the models refuse (too deep, unstable) is no proposal.
    }
  }
  return best;
}

// A fitted value this share of its log range from an end is "at the bound" [-].
constexpr double kAtBound = 0.02;

// The fitted parameters at an end of their fit range, or moved far from the config's value: a fit compensating for
// physics it does not have.
std::vector<Suspect> Suspects(const Dataset& data, const Recalibration& fit, const Model& config, double factor,
                              double support_bic, int* simulations, const MeasurementFit* fault = nullptr) {
  std::vector<Suspect> out;
  const double bic_fit = Bic(fit.channel_rss_after, fit.channel_count, fit.values.size(), data.Information());
  for (const auto& [name, value] : fit.values) {
    if (name.rfind("measurement.", 0) == 0) continue;  // the fault itself, reported as such
    const auto bounds = fit.bounds.at(name);
    double start = 0.0;
    try {
      start = GetRomParameter(config, name);
    } catch (const std::exception&) {
      start = 0.0;  // a parameter the config does not have (a discovered term's): no config value to compare
    }
    // Within kAtBound (in log) of an end of the range the fit was allowed.
    const double span = std::log(bounds.second / bounds.first);
    const bool low = std::log(value / bounds.first) < kAtBound * span,
               high = std::log(bounds.second / value) < kAtBound * span;
    if (low || high) {
      out.push_back({name, value, start,
                     std::string("at the ") + (low ? "lower" : "upper") + " end of its range [" +
                         FormatShort(bounds.first) + ", " + FormatShort(bounds.second) + "]"});
    } else if (start > 0.0 && (value > factor * start || value < start / factor)) {
      out.push_back({name, value, start, "moved x" + FormatShort(value / start, 3) + " from the config's value"});
    } else {
      continue;
    }
    if (start > 0.0) {
      Model reset = fit.scenario;
      try {
        SetRomParameter(reset, name, start);
        std::vector<double> rss;
        std::vector<std::size_t> n;
        ChannelRss(data, reset, &rss, &n, fault ? &fault->model : nullptr, fault ? fault->estimate : 0.0);
        ++*simulations;
        out.back().delta_bic_reset = Bic(rss, n, fit.values.size(), data.Information()) - bic_fit;
        out.back().constrained = out.back().delta_bic_reset > support_bic;
      } catch (const std::exception&) {
        // The config's value cannot be simulated with the others as fitted: it stays suspect.
      }
    }
  }
  return out;
}

std::vector<Unexplained> UnexplainedOf(const ResidualTest& t) {
  std::vector<Unexplained> out;
  for (const CellTest& c : t.cells) {
    if (c.passes) continue;
    out.push_back({c.channel, c.phase, c.t_start_s, c.t_end_s, c.trials, c.size});
  }
  std::sort(out.begin(), out.end(), [](const Unexplained& a, const Unexplained& b) { return a.size > b.size; });
  return out;
}

std::string TestLine(const std::string& what, const ResidualTest& t) {
  if (t.passes)
    return what + ": the residual passes the noise test (" + FormatShort(t.size_overall, 3) + " x noise RMS)";
  const CellTest& w = t.cells[static_cast<std::size_t>(t.worst)];
  return what + ": the residual is not noise: " + w.channel + " during " + PhaseName(w.phase) + " carries " +
         FormatShort(w.size, 3) + " noise units beyond the noise (Ljung-Box p " + FormatShort(w.p_value, 2) + ")";
}

// A robot whose own parameters re-fitted explain its hops may instead carry physics of its own that the config
// leaves out, with its parameters as rated: a spring that returns less than it stores reads, on a release, as a
// weaker spring wound with less. When a robot-side term fitted with the robot's parameters held at the config's
// explains the hops as well as the re-fitted parameters do, the hops cannot tell the two apart: confounded, with the
// hop that would separate them.
template <typename Say>
void RobotAlias(const Dataset& data, const Model& model, const std::vector<std::string>& existing,
                const Recalibration& recal, double bic_baseline, const DiagnosisOptions& options, Diagnosis& d,
                const Say& say) {
  const double bic_recal = Bic(recal.channel_rss_after, recal.channel_count, existing.size(), data.Information());
  std::vector<std::string> moved, held;
  for (const std::string& p : existing) {
    const double given = GetRomParameter(model, p), fitted = recal.values.at(p);
    if (!FindRobotParameter(p)) {
      held.push_back(p);
    } else if (given == 0.0 ? fitted != 0.0 : std::abs(fitted / given - 1.0) > 0.01) {
      moved.push_back(p + (given == 0.0 ? " = " + FormatShort(fitted, 3) : " x" + FormatShort(fitted / given, 3)));
    }
  }
  if (moved.empty()) return;
  // The fit starts from the re-fit's other parameters (the term stands in for the robot's only) with the robot's
  // back at the config's.
  Model start = recal.scenario;
  for (const std::string& p : existing) {
    if (const RobotParameterSpec* r = FindRobotParameter(p)) r->slot(start.robot()) = GetRomParameter(model, p);
  }
  for (const CandidateTerm& c : MissingTerms(model, data)) {
    if (!FindRobotTerm(c.term)) continue;
    std::vector<std::string> names = held;
    names.insert(names.end(), c.params.begin(), c.params.end());
    Recalibration fit;
    try {
      fit = Recalibrate(data, WithTerm(start, c), names);
    } catch (const std::exception&) {
      continue;
    }
    d.simulations += fit.evaluations;
    const double bic = Bic(fit.channel_rss_after, fit.channel_count, names.size(), data.Information());
    const bool at_lower = std::all_of(c.params.begin(), c.params.end(), [&](const std::string& p) {
      const auto& [lo, hi] = fit.bounds.at(p);
      const double v = fit.values.at(p);
      return lo > 0.0 ? std::log(v / lo) < kAtBound * std::log(hi / lo) : v <= kAtBound * hi;
    });
    if (at_lower || !(bic - bic_baseline < -options.support_bic) || !(bic - bic_recal < options.confound_bic)) continue;
    d.verdict = "confounded";
    d.confounded_with = {"parameters_only", c.term};
    d.separating_trial = Separate(data, recal.scenario, fit.scenario);
    const SeparatingTrial& s = d.separating_trial;
    std::string value;
    for (const std::string& p : c.params)
      value += (value.empty() ? "" : ", ") + p + " = " + FormatShort(fit.values.at(p), 3);
    say("the robot's parameters re-fitted (" +
        [&] {
          std::string m;
          for (const std::string& x : moved) m += (m.empty() ? "" : ", ") + x;
          return m;
        }() +
        ") and " + c.term + " with them as the config rates them (" + value + ", delta BIC " +
        FormatShort(bic - bic_recal) + " against the re-fit) explain these hops alike: a hop at " +
        FormatShort(s.angle_deg) + " deg" +
        (s.command_N != 0.0
             ? " with a leg command of " + FormatShort(s.command_N, 3) + " N from " +
                   FormatShort(s.command_start_s * 1e3, 3) + " to " + FormatShort(s.command_end_s * 1e3, 3) + " ms"
             : "") +
        " would separate them");
    return;
  }
}

}  // namespace

Mismatch Locate(const Dataset& data, const std::vector<Resimulation>& sims, double window_fraction) {
  const std::vector<double>& scale = data.scale;
  const std::vector<TrialData>& trials = data.trials;
  const std::vector<ChannelSpec>& table = data.table();
  auto index = [&](const std::string& channel) {
    return static_cast<std::size_t>(
        std::find_if(table.begin(), table.end(), [&](const ChannelSpec& c) { return channel == c.name; }) -
        table.begin());
  };
  Mismatch m;
  // Scaled sum of squares per channel x phase over trials, and per trial x channel, from each trial's residuals.
  std::map<std::pair<std::size_t, Phase>, double> cell;
  std::vector<std::vector<double>> per_trial(trials.size(), std::vector<double>(table.size(), 0.0));
  double total = 0.0;
  for (std::size_t k = 0; k < trials.size(); ++k) {
    m.residuals.push_back(ResidualsByPhase(trials[k], sims[k], table));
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
  m.channel = table[c].name;
  m.phase = worst->first.second;
  m.share = total > 0.0 ? worst->second / total : 0.0;
  double largest = 0.0;
  for (const auto& t : per_trial) largest = std::max(largest, t[c]);
  std::vector<std::size_t> carrying;
  for (std::size_t k = 0; k < trials.size(); ++k) {
    const auto& ids = trials[k].ids;
    const auto local = static_cast<std::size_t>(std::find(ids.begin(), ids.end(), c) - ids.begin());
    const std::size_t n = local < ids.size() ? trials[k].observed[local] : 0;
    m.by_trial.push_back({trials[k].source(), trials[k].angle_rad * 180.0 / M_PI,
                          n ? std::sqrt(per_trial[k][c] / static_cast<double>(n)) : 0.0});
    if (per_trial[k][c] >= kCarryingFraction * largest && largest > 0.0) {
      m.trials.push_back(trials[k].source());
      carrying.push_back(k);
    }
  }
  // The window: the moving mean square of the residual over the carrying trials (aligned grids share t = 0, so a
  // sample index is a time), its peak within the phase, and the contiguous stretch around it above window_fraction
  // of that peak. Prefix sums make each moving mean one subtraction.
  std::vector<double> ms, t;
  std::vector<bool> in_phase;
  for (std::size_t k : carrying) {
    const auto& ids = trials[k].ids;
    const auto local = static_cast<std::size_t>(std::find(ids.begin(), ids.end(), c) - ids.begin());
    const std::size_t n = trials[k].samples();
    std::vector<double> e(n);
    RawResidual(trials[k], local, sims[k].channels[local], e.data());
    std::vector<double> prefix(n + 1, 0.0);
    for (std::size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + std::pow(scale[c] * e[i], 2);
    if (ms.size() < n) {
      ms.resize(n, 0.0);
      t.resize(n, 0.0);
      in_phase.resize(n, false);
    }
    const auto half = std::max<std::size_t>(1, static_cast<std::size_t>(kWindowHalfWidth * static_cast<double>(n)));
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t lo = i > half ? i - half : 0, hi = std::min(n - 1, i + half);
      ms[i] += (prefix[hi + 1] - prefix[lo]) / static_cast<double>(hi - lo + 1);
      t[i] = trials[k].aligned.t_s[i];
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

Diagnosis Diagnose(const std::vector<AlignedTrial>& trials, const Model& model, const DiagnosisOptions& options,
                   const Progress& progress) {
  return Diagnose(MakeDataset(trials), model, options, progress);
}

Diagnosis Diagnose(const Dataset& data, const Model& model, const DiagnosisOptions& options, const Progress& progress) {
  options.Validate();
  if (data.trials.empty()) throw InvalidArgument("diagnosis needs at least one recorded trial");
  Diagnosis d;
  d.baseline_model = model;
  d.noise_nrmse = data.noise_nrmse;
  d.channels = data.channels;
  const double noise = data.noise_total;
  auto say = [&](const std::string& line) {
    d.reasoning.push_back(line);
    if (progress) progress(line);
  };
  std::vector<std::string> existing = options.existing;
  if (existing.empty() && !model.IsRobot()) existing = FittableRomParameters(model);
  if (existing.empty()) {
    // A robot's by default: every parameter the model enables, less those its hops cannot see (a light damper, the
    // plastic branch's stiffness): fitted, they wander to the ends of their ranges and open false minima for the
    // others. On the plate such a parameter can still matter once it has moved by decades (the plastic branch's
    // stiffness falls tenfold for a bed that gives back less), and every one is fitted.
    const std::vector<std::string> all = FittableRomParameters(model);
    const std::vector<double> seen = TenPercentChiSquares(data, model, all);
    d.simulations += 1 + static_cast<int>(all.size());
    for (std::size_t k = 0; k < all.size(); ++k) {
      const std::string& p = all[k];
      const double chi2 = seen[k];
      if (chi2 >= options.support_bic) {
        existing.push_back(p);
      } else {
        d.not_fitted.push_back(p);
        say("not fitted: " + p + " = " + FormatShort(GetRomParameter(model, p)) + " (10 % more moves the recordings' " +
            "chi-square by " + FormatShort(chi2, 3) + ", less than the support threshold " +
            FormatShort(options.support_bic) + ": they cannot pin it); held at the config's value");
      }
    }
  }
  if (existing.empty()) throw InvalidArgument("the model enables no law with a parameter the recordings can fit");
  auto note = [&](const std::string& line) {
    if (progress) progress(line);
  };

  // Baseline, then the existing parameters re-fitted.
  note("recalibrating " + std::to_string(existing.size()) + " parameters on " + std::to_string(data.size()) +
       " trials");
  const Recalibration recal = Recalibrate(data, model, existing);
  d.simulations += recal.evaluations;
  d.recalibrated = recal.values;
  d.recalibrated_model = recal.scenario;
  d.baseline.train_nrmse = recal.nrmse_before;
  d.baseline.heldout_nrmse = data.size() > 1 ? recal.nrmse_before : d.baseline.heldout_nrmse;  // nothing fitted
  d.recalibrated_fit.train_nrmse = recal.nrmse_after;
  const double bic_baseline = Bic(recal.channel_rss_before, recal.channel_count, 0, data.Information());
  const double bic_recal = Bic(recal.channel_rss_after, recal.channel_count, existing.size(), data.Information());
  d.delta_bic_recalibrated = bic_recal - bic_baseline;
  // Simulated once each: the noise tests use them, and the located mismatch at the end.
  const std::vector<Resimulation> baseline_sims = SimulateAll(data, model);
  const std::vector<Resimulation> recal_sims = SimulateAll(data, recal.scenario);
  d.baseline_test = TestResiduals(data, baseline_sims, options.residual_test);
  d.recalibrated_test = TestResiduals(data, recal_sims, options.residual_test);
  say("baseline NRMSE " + FormatShort(recal.nrmse_before) + " (noise level " + FormatShort(noise) +
      "); recalibrating " + std::to_string(existing.size()) + " parameters gives " + FormatShort(recal.nrmse_after) +
      ", delta BIC " + FormatShort(d.delta_bic_recalibrated));
  say(TestLine("recalibrated", d.recalibrated_test));
  note("leave-one-trial-out: recalibrated model");
  // Each fold starts from the full fit: the fold's optimum lies near it.
  const Heldout recal_out =
      LeaveOneOut(data, existing, [&](std::size_t) { return std::vector<Model>{recal.scenario}; });
  d.simulations += recal_out.simulations;
  d.recalibrated_fit.heldout_nrmse = recal_out.nrmse;
  d.heldout_recalibrated = recal_out.models;

  // Measurement faults, fitted on top of the recalibrated model.
  const MeasurementFit* fault = nullptr;
  ResidualTest fault_test;  // what the fault leaves
  if (options.measurement) {
    note("trying measurement faults: a pose delay, a channel's scale");
    d.measurement_candidates = SearchMeasurement(data, recal.scenario, model, existing, &d.simulations);
    // A fault is an explanation only if what it leaves is noise: a delay that takes the edge off a missing law and
    // leaves a structured residual is not a recording fault.
    for (const MeasurementFit& m : d.measurement_candidates) {
      if (!(m.delta_bic < -options.support_bic)) break;
      ResidualTest t =
          TestResiduals(data, SimulateAll(data, m.fit.scenario), options.residual_test, &m.model, m.estimate);
      if (t.passes) {
        fault = &m;
        fault_test = std::move(t);
        break;
      }
      say(m.kind + (m.channel.empty() ? "" : " of " + m.channel) + " " + FormatShort(m.estimate, 4) +
          " is supported by BIC (" + FormatShort(m.delta_bic) + ") but leaves a residual that is not noise: no fault");
    }
  }

  // Terms added one after another while each is supported by BIC, predicts held-out trials better by more than the
  // spread of that prediction over the trials, and explains a real share of what is above the noise. The first
  // round's fits start from the model as given, not from its recalibration: without the missing term, a
  // recalibration can drive parameters to the ends of their range to mimic it, and a fit from there stalls. Later
  // rounds start from the model with the terms found so far.
  Model current = model, current_fitted = recal.scenario;
  std::vector<std::string> names = existing;
  double current_bic = bic_recal;
  FitScore current_score = d.recalibrated_fit;
  Heldout current_out = recal_out;
  ResidualTest current_test = d.recalibrated_test;
  Recalibration current_fit = recal;
  std::vector<Model> current_heldout(data.size(), model);
  double best_term_delta_bic = std::numeric_limits<double>::infinity();
  for (std::size_t round = 0; round < options.max_terms; ++round) {
    // Once the residual is noise there is nothing left to explain (the first round always runs: an effect can hide
    // below the noise of single samples and still be found).
    if (round > 0 && current_test.passes) {
      say("the remaining residual passes the noise test: no further term tried");
      break;
    }
    std::vector<CandidateTerm> discovered;
    if (options.discover) {
      note("discovery: regressing the residual on the feature library");
      const Discovery found = Discover(data, current_fitted, names, options.discovery,
                                       "discovered" + std::to_string(round + 1), &d.simulations);
      if (round == 0) d.discovery = found;
      if (!found.terms.empty()) {
        say("discovery: the residual beyond the existing parameters (NRMSE " + FormatShort(found.residual_nrmse, 3) +
            (found.rows > 0 ? "; the bed's force residual " + FormatShort(found.residual_rms_N, 3) + " N RMS, noise " +
                                  FormatShort(found.sigma_N, 3) + " N"
                            : std::string()) +
            ") is explained by " + found.formula + " (" + found.name + ")");
        discovered.push_back(DiscoveredTerm(found.name, found.terms));
      } else {
        say("discovery: " + found.why_not);
      }
    }
    const std::vector<TermFit> round_fits =
        SearchTerms(data, current, names, current_bic, discovered, progress, &d.simulations);
    if (round == 0) d.candidates = round_fits;
    if (round_fits.empty()) {
      say("no candidate term is left to try");
      break;
    }
    // A discovered term and one of the ROM's own laws of the same physics that fit alike: the law is kept (its
    // coefficients mean what docs/rom.md says).
    std::size_t pick = 0;
    for (std::size_t i = 1; i < round_fits.size(); ++i) {
      if (round_fits[0].candidate.source == "discovered" && round_fits[i].candidate.source == "named" &&
          FamilyOf(round_fits[i].term) == FamilyOf(round_fits[0].term) &&
          round_fits[i].delta_bic - round_fits[0].delta_bic < options.confound_bic) {
        pick = i;
        break;
      }
    }
    const TermFit& best = round_fits[pick];
    if (round == 0) best_term_delta_bic = round_fits.front().delta_bic;
    if (!(best.delta_bic < -options.support_bic)) {
      say("best candidate " + best.term + ": delta BIC " + FormatShort(best.delta_bic) + ", not below -" +
          FormatShort(options.support_bic) + ": no term supported");
      break;
    }
    // A term the fit drives to nothing (every coefficient at the lower end of its range) is not there: what it gained
    // came from refitting the other parameters along with it.
    if (!best.candidate.params.empty() &&
        std::all_of(best.candidate.params.begin(), best.candidate.params.end(), [&](const std::string& p) {
          const auto b = best.full.bounds.find(p);
          const auto v = best.full.values.find(p);
          return b != best.full.bounds.end() && v != best.full.values.end() &&
                 std::log(v->second / b->second.first) < kAtBound * std::log(b->second.second / b->second.first);
        })) {
      say(best.term + " is supported by BIC (" + FormatShort(best.delta_bic) +
          ") only with its coefficients at the lower end of their range: the fit drives it to nothing, and the gain is "
          "the other parameters' refit; not added");
      break;
    }
    // A measurement fault that explains the recordings better than any physics term: it is the verdict.
    if (round == 0 && fault && fault->delta_bic < best.delta_bic - options.confound_bic) break;
    // After a first term, what is left may be that term's own form error (a truth outside the library). When the
    // open search finds no stable feature in it, a law of other physics that lowers it would only make up for that
    // form: it is not a discovery.
    if (round > 0 && options.discover && discovered.empty() && best.candidate.source == "named" &&
        std::none_of(d.missing_physics.begin(), d.missing_physics.end(),
                     [&](const MissingTerm& m) { return FamilyOf(m.term) == FamilyOf(best.term); })) {
      say(best.term + " lowers the residual left by " + d.missing_physics.back().term + " (delta BIC " +
          FormatShort(best.delta_bic) +
          "), but the open search finds no stable feature in that residual: a law of other physics would only make "
          "up for the form of the term found; not added");
      break;
    }
    const std::vector<std::string> with = FittedWith(names, best.candidate);
    note("leave-one-trial-out: with " + best.term);
    const Heldout out = LeaveOneOut(data, with, [&](std::size_t k) {
      return std::vector<Model>{best.full.scenario, WithTerm(current_heldout[k], best.candidate)};
    });
    d.simulations += out.simulations;
    MissingTerm mt;
    mt.term = best.term;
    mt.source = best.candidate.source;
    for (const rom::ExtraTerm& e : best.candidate.extra) {
      const int i = rom::FindExtraTerm(best.full.scenario.terrain(), e.name());
      mt.formula += (mt.formula.empty() ? "" : " + ") + best.full.scenario.terrain().extra_terms[i].Formula();
    }
    mt.parameters = best.parameters;
    mt.delta_bic = best.delta_bic;
    if (!std::isnan(out.nrmse)) {
      mt.heldout_gain = current_score.heldout_nrmse - out.nrmse;
      mt.heldout_gain_spread = GainSpread(current_out, out, options.seed + 101 * static_cast<unsigned>(round));
      // Held out, the term must predict better by more than the prediction's own spread over the trials, and take
      // a real share of the held-out power above the noise.
      const double before2 = current_score.heldout_nrmse * current_score.heldout_nrmse;
      const double excess = before2 - noise * noise;
      const double explained = before2 - out.nrmse * out.nrmse;
      const bool better = mt.heldout_gain > std::max(0.0, mt.heldout_gain_spread);
      const bool substantial = !(excess > 0.0) || explained >= options.min_explained_excess * excess;
      if (!better || !substantial) {
        say(best.term + " is supported by BIC (" + FormatShort(best.delta_bic) + ") but held out it predicts " +
            FormatShort(out.nrmse) + " against " + FormatShort(current_score.heldout_nrmse) + " (gain " +
            FormatShort(mt.heldout_gain, 3) + ", spread " + FormatShort(mt.heldout_gain_spread, 3) + ", " +
            FormatShort(excess > 0.0 ? 100.0 * explained / excess : 100.0, 3) +
            " % of the power above the noise): not added");
        break;
      }
    }
    // Another supported term of other physics that fits as well: these trials cannot tell them apart. (Two forms
    // of one physics, a named law and a discovered term of its family, are not confounded: the better one is kept.)
    // Asked only of a term that has earned its place held out: two terms that are each no discovery are not a
    // confounded one.
    std::vector<const TermFit*> rivals;
    for (std::size_t i = 0; i < round_fits.size(); ++i) {
      const TermFit& c = round_fits[i];
      if (i == pick) continue;
      if (c.delta_bic < -options.support_bic && c.delta_bic - best.delta_bic < options.confound_bic &&
          FamilyOf(c.term) != FamilyOf(best.term))
        rivals.push_back(&c);
    }
    if (!rivals.empty()) {
      d.verdict = "confounded";
      d.confounded_with.push_back(best.term);
      for (const TermFit* r : rivals) d.confounded_with.push_back(r->term);
      d.separating_trial = Separate(data, best.full.scenario, rivals.front()->full.scenario);
      say(best.term + " (delta BIC " + FormatShort(best.delta_bic) + ") and " + rivals.front()->term + " (" +
          FormatShort(rivals.front()->delta_bic) + ") fit these trials equally well (within " +
          FormatShort(options.confound_bic) + "); a trial at " + FormatShort(d.separating_trial.angle_deg) + " deg, " +
          FormatShort(d.separating_trial.f_max_N) + " N over " + FormatShort(d.separating_trial.t_end_s) +
          " s would separate them");
      break;
    }
    note("bootstrap: " + std::to_string(options.bootstrap) + " resamples for " + best.term);
    // Resamples of one or two trials are one or two distinct sets: no interval worth the name.
    if (data.size() < 3 && options.bootstrap > 0)
      say("no bootstrap interval for " + best.term + ": it needs at least 3 trials");
    if (data.size() >= 3)
      mt.ci95 = BootstrapCi(data, best.full.scenario, with, best.candidate.params, options.bootstrap,
                            options.seed + static_cast<unsigned>(round), &d.simulations);
    say("added " + mt.term + (mt.source == "discovered" ? " (discovered: " + mt.formula + ")" : "") + ": delta BIC " +
        FormatShort(mt.delta_bic) + ", NRMSE " + FormatShort(current_score.train_nrmse) + " -> " +
        FormatShort(best.nrmse) + ", held out " + FormatShort(current_score.heldout_nrmse) + " -> " +
        FormatShort(out.nrmse));
    d.missing_physics.push_back(mt);
    current = best.full.scenario;
    current_fitted = best.full.scenario;
    current_fit = best.full;
    names = with;
    current_bic = best.bic;
    current_score = {best.nrmse, out.nrmse, ""};
    current_out = out;
    current_heldout = out.models;
    current_test = TestResiduals(data, SimulateAll(data, current), options.residual_test);
    say(TestLine("with " + mt.term, current_test));
  }

  if (d.verdict.empty() && fault && d.missing_physics.empty() &&
      fault->delta_bic < best_term_delta_bic - options.confound_bic) {
    d.verdict = "measurement";
    d.measurement.push_back({fault->kind, fault->channel, fault->estimate, fault->delta_bic});
    // Another fault that explains the recordings as well (a depth gain and a slip gain both fix the ratio of depth
    // to slip): both are reported, the recordings cannot tell them apart.
    for (const MeasurementFit& other : d.measurement_candidates) {
      if (&other != fault && other.delta_bic - fault->delta_bic < options.confound_bic) {
        d.measurement.push_back({other.kind, other.channel, other.estimate, other.delta_bic});
        say("the recordings cannot tell " + fault->kind + (fault->channel.empty() ? "" : " of " + fault->channel) +
            " from " + other.kind + (other.channel.empty() ? "" : " of " + other.channel) + " " +
            FormatShort(other.estimate, 4) + " (delta BIC " + FormatShort(other.delta_bic) + ")");
      }
    }
    d.final_model = fault->fit.scenario;
    d.augmented = {fault->fit.nrmse_after, std::numeric_limits<double>::quiet_NaN(),
                   "not computed for a recording fault: it is estimated on all trials at once and corrects the "
                   "recordings, not the model; the recalibrated model's held-out score is the one to compare"};
    d.heldout_final = recal_out.models;
    d.final_test = fault_test;
    d.suspect = Suspects(data, fault->fit, model, options.suspect_factor, options.support_bic, &d.simulations, fault);
    say("a measurement fault explains the recordings better than any physics term: " + fault->kind +
        (fault->channel.empty() ? "" : " of " + fault->channel) + " " + FormatShort(fault->estimate, 4) +
        (fault->kind == "pose_delay" ? " s" : "") + " (delta BIC " + FormatShort(fault->delta_bic) + ")");
    say(TestLine("with the fault corrected", d.final_test));
    d.unexplained = UnexplainedOf(d.final_test);
    d.mismatch = Locate(data, recal_sims, options.window_fraction);
    say("verdict: " + d.verdict);
    return d;
  }

  d.final_model = d.missing_physics.empty() ? d.recalibrated_model : current;
  d.augmented = current_score;
  d.heldout_final = d.missing_physics.empty() ? recal_out.models : current_heldout;
  d.final_test = d.missing_physics.empty() ? d.recalibrated_test : current_test;
  d.suspect = Suspects(data, d.missing_physics.empty() ? recal : current_fit, model, options.suspect_factor,
                       options.support_bic, &d.simulations);
  for (const Suspect& s : d.suspect) {
    if (s.constrained) {
      say("suspect: " + s.parameter + " = " + FormatShort(s.value) + " " + s.reason +
          " (the fit may be making up for physics the model does not have)");
    } else {
      say("unconstrained: " + s.parameter + " = " + FormatShort(s.value) + " " + s.reason +
          ", but setting it back changes BIC by only " + FormatShort(s.delta_bic_reset, 3) +
          ": the recordings barely constrain it");
    }
  }
  d.unexplained = UnexplainedOf(d.final_test);
  if (d.verdict.empty()) {
    if (!d.missing_physics.empty()) {
      d.verdict = "missing_physics";
    } else if (!d.final_test.passes) {
      // Nothing the model can switch on or discover explains it, and it is not noise: physics is missing.
      d.verdict = "missing_physics";
      say("no term explains the residual, but it is not noise: missing physics, unexplained");
    } else if (d.delta_bic_recalibrated < -options.support_bic) {
      d.verdict = "parameters_only";
      if (model.IsRobot()) RobotAlias(data, model, existing, recal, bic_baseline, options, d, say);
    } else {
      d.verdict = "consistent";
    }
  }
  // The mismatch the verdict is about: what recalibration leaves when physics is missing, else the model as given.
  const bool after_recal = d.verdict == "missing_physics" || d.verdict == "confounded";
  d.mismatch = Locate(data, after_recal ? recal_sims : baseline_sims, options.window_fraction);
  say("verdict: " + d.verdict);
  return d;
}

}  // namespace granular_hopper::diagnosis
