#include "granular_hopper/diagnosis/recalibrate.h"

#include <ceres/ceres.h>
#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <exception>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::diagnosis {

using core::InvalidArgument;

namespace {

std::string FormatList(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + core::FormatShort(v[i]);
  return s + "]";
}

constexpr const char* kTableNode = "friction.mu@";
constexpr const char* kExtraTerm = "extra_terms.";

// The entry of the friction table a name such as friction.mu@30 stands for (its angle in degrees).
std::size_t TableNode(const RomTerrainConfig& t, const std::string& name) {
  char* end = nullptr;
  const double deg = std::strtod(name.c_str() + std::strlen(kTableNode), &end);
  for (std::size_t i = 0; end != nullptr && *end == '\0' && i < t.friction.table_angle_deg.size(); ++i) {
    if (std::abs(t.friction.table_angle_deg[i] - deg) < 1e-6) return i;
  }
  throw InvalidArgument("ROM parameter '" + name + "' names no entry of the friction table (angles " +
                        FormatList(t.friction.table_angle_deg) + " deg)");
}

int ExtraTermIndex(const RomTerrainConfig& t, const std::string& name) {
  const int i = rom::FindExtraTerm(t, name.substr(std::strlen(kExtraTerm)));
  if (i < 0) {
    std::string known;
    for (const rom::ExtraTerm& e : t.extra_terms) known += (known.empty() ? "" : ", ") + e.name();
    throw InvalidArgument("ROM parameter '" + name + "' names no extra term of the model (it has " +
                          (known.empty() ? std::string("none") : known) + ")");
  }
  return i;
}

bool StartsWith(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

[[noreturn]] void UnknownParameter(const std::string& name) {
  std::string known;
  for (const rom::RomLawSpec& law : rom::RomLawTable()) {
    for (const rom::RomParameterSpec& p : law.parameters) known += rom::ParameterName(law, p) + ", ";
  }
  for (const RobotParameterSpec& r : RobotParameterTable()) known += std::string(r.name) + " (robot), ";
  throw InvalidArgument("ROM parameter '" + name + "' is not one a recalibration can fit: expected " + known +
                        "friction.mu@ANGLE_DEG (a friction-table entry) or extra_terms.NAME (an extra term's "
                        "coefficient)");
}

// The range a parameter's value must lie in.
core::Interval RangeOf(const std::string& name) {
  if (const RobotParameterSpec* r = FindRobotParameter(name)) return r->range;
  if (StartsWith(name, kTableNode)) return core::Interval::Closed(0.0, 2.0);
  if (StartsWith(name, kExtraTerm)) return core::Interval::NonNegative();
  const rom::RomLawSpec* law = nullptr;
  const rom::RomParameterSpec* p = nullptr;
  if (!rom::FindParameter(name, &law, &p)) UnknownParameter(name);
  return p->range;
}

// Where each trial's residuals start in the stacked vector; offset.back() = count.
std::vector<std::size_t> Offsets(const Dataset& d) {
  std::vector<std::size_t> offset{0};
  for (const TrialData& t : d.trials) offset.push_back(offset.back() + t.samples() * t.channels.size());
  return offset;
}

// Residuals of one model against every trial, scaled as the dataset says. Trials are simulated in parallel (each
// writes its own slice, so the result does not depend on the thread count); the first failure is rethrown.
std::vector<double> ScaledResiduals(const Dataset& d, const std::vector<std::size_t>& offset, const Model& model,
                                    const MeasurementModel* measurement = nullptr, double value = 0.0) {
  const std::size_t n_trials = d.trials.size();
  std::vector<double> out(offset.back());
  std::vector<std::exception_ptr> failure(n_trials);
#pragma omp parallel for schedule(dynamic)
  for (std::size_t k = 0; k < n_trials; ++k) {
    try {
      const TrialData& t = d.trials[k];
      auto simulated = Resimulate(t, model).channels;
      if (measurement) measurement->apply(value, t, simulated);
      for (std::size_t c = 0; c < simulated.size(); ++c)
        WhitenedResidual(d, t, c, simulated[c], out.data() + offset[k] + c * t.samples());
    } catch (...) {
      failure[k] = std::current_exception();
    }
  }
  for (const auto& f : failure) {
    if (f) std::rethrow_exception(f);
  }
  return out;
}

// Fitted coordinates: ln v = c + h tanh(x - kOffset), which keeps v positive and within its range [e^(c-h), e^(c+h)]
// smoothly. Ceres' own bounds would end its trust-region steps in a line search that evaluates the numeric Jacobian
// several times per iteration; a clamp would leave the cost flat beyond a bound, with no slope to come back along.
// The offset keeps x away from zero, where Ceres' relative difference step would vanish.
constexpr double kOffset = 10.0;
struct Coordinates {
  std::vector<double> c, h;
  double Value(std::size_t k, double x) const { return std::exp(c[k] + h[k] * std::tanh(x - kOffset)); }
  // The coordinate of value v (strictly inside the range).
  double Of(std::size_t k, double v) const {
    return kOffset + std::atanh(std::clamp((std::log(v) - c[k]) / h[k], -1.0 + 1e-12, 1.0 - 1e-12));
  }
  void Add(double lo, double hi) {
    c.push_back(0.5 * (std::log(lo) + std::log(hi)));
    h.push_back(0.5 * (std::log(hi) - std::log(lo)));
  }
  // The model with the named parameters at coordinates x.
  Model Apply(const Model& model, const std::vector<std::string>& names, const double* x) const {
    Model sc = model;
    for (std::size_t k = 0; k < names.size(); ++k) SetRomParameter(sc, names[k], Value(k, x[k]));
    return sc;
  }
};

struct ModelResiduals {
  const Dataset* data;
  const MeasurementModel* measurement;  // or null
  const std::vector<std::size_t>* offset;
  const Model* model;
  const std::vector<std::string>* names;
  const Coordinates* coordinates;
  int* evaluations;
  bool operator()(double const* const* x, double* residuals) const {
    // A trial step (or a difference probe) the model refuses or cannot integrate is a step Ceres must not take;
    // exceptions must not unwind through the solver.
    ++*evaluations;
    try {
      const Model sc = coordinates->Apply(*model, *names, x[0]);
      const double value =
          measurement ? coordinates->Value(names->size(), x[0][names->size()]) - measurement->offset : 0.0;
      const std::vector<double> r = ScaledResiduals(*data, *offset, sc, measurement, value);
      std::copy(r.begin(), r.end(), residuals);
      return true;
    } catch (const std::exception&) {
      return false;
    }
  }
};

// Ceres logs through glog each solve that ends on an evaluation the model refused (a fault's delay beyond the
// recording, a step the integrator cannot take); the fit expects those and goes on, so they are no error for the
// user. A program that set up glog itself keeps its own levels.
void QuietSolverLog() {
  static const bool quiet = [] {
    if (!google::IsGoogleLoggingInitialized()) FLAGS_minloglevel = google::GLOG_FATAL;
    return true;
  }();
  (void)quiet;
}

ceres::NumericDiffOptions DiffOptions(bool robot) {
  ceres::NumericDiffOptions o;
  // The simulated channels move in tiny steps as contact and friction events cross step boundaries; a difference
  // step of 1e-8 in ln v can straddle one and report a slope of noise. ~1e-4 in ln v (0.01 % of the value) averages
  // over them on the plate: fits that stalled short of the optimum now reach it. A hop's eight sole segments touch
  // down and lift off one by one and its take-off amplifies what they leave over the whole flight: its steps are
  // ~100 times coarser, and so is its difference step (~1 % in ln v).
  o.relative_step_size = robot ? 1.5e-4 : 1.5e-6;  // of x ~ kOffset: in tanh's argument, / kOffset
  return o;
}

// Sum of squares and count per row of the channel table of residuals laid out as ScaledResiduals writes them: trial
// by trial, channel by channel, a slot each (a slot without a sample holds 0 and is not counted).
void ChannelSums(const Dataset& d, const std::vector<double>& r, std::vector<double>* rss,
                 std::vector<std::size_t>* n) {
  rss->assign(d.table().size(), 0.0);
  n->assign(d.table().size(), 0);
  std::size_t j = 0;
  for (const TrialData& t : d.trials) {
    for (std::size_t c = 0; c < t.channels.size(); ++c) {
      const std::size_t id = t.ids[c];
      for (std::size_t i = 0; i < t.channels[c].size(); ++i, ++j) (*rss)[id] += r[j] * r[j];
      (*n)[id] += t.observed[c];
    }
  }
}

// A fitted parameter stays within this factor of the model's value, either way [-].
constexpr double kMaxFactor = 1e3;

// The largest value a parameter may take (0: none).
double UpperBound(const std::string& name) {
  const double hi = RangeOf(name).hi;
  return std::isfinite(hi) ? hi : 0.0;
}

}  // namespace

double ScaledNrmse(const Dataset& data, const Model& model) {
  const std::vector<double> r = ScaledResiduals(data, Offsets(data), model);
  double sum = 0.0;
  for (double x : r) sum += x * x;
  const std::size_t n = data.ResidualCount();
  return n == 0 ? 0.0 : std::sqrt(sum / static_cast<double>(n));
}

void ChannelRss(const Dataset& data, const Model& model, std::vector<double>* rss, std::vector<std::size_t>* count,
                const MeasurementModel* measurement, double value) {
  ChannelSums(data, ScaledResiduals(data, Offsets(data), model, measurement, value), rss, count);
}

double GetRomParameter(const Model& sc, const std::string& name) {
  if (const RobotParameterSpec* r = FindRobotParameter(name)) {
    RobotScenario robot = sc.robot();  // the table's slots are writable; reading one costs a copy
    return r->slot(robot);
  }
  const RomTerrainConfig& t = sc.terrain();
  if (StartsWith(name, kTableNode)) return t.friction.table_mu[TableNode(t, name)];
  if (StartsWith(name, kExtraTerm)) return std::abs(t.extra_terms[ExtraTermIndex(t, name)].coefficient());
  const rom::RomLawSpec* law = nullptr;
  const rom::RomParameterSpec* p = nullptr;
  if (!rom::FindParameter(name, &law, &p)) UnknownParameter(name);
  return rom::ValueOf(*p, t);
}

void SetRomParameter(Model& sc, const std::string& name, double value) {
  core::RequireIn("ROM parameter " + name, value, RangeOf(name), "");
  if (const RobotParameterSpec* r = FindRobotParameter(name)) {
    r->slot(sc.robot()) = value;
    return;
  }
  RomTerrainConfig& t = sc.terrain();
  if (StartsWith(name, kTableNode)) {
    t.friction.table_mu[TableNode(t, name)] = value;
  } else if (StartsWith(name, kExtraTerm)) {
    // The magnitude is fitted; the sign is the term's (a discovered term keeps the sign its regression found).
    rom::ExtraTerm& e = t.extra_terms[ExtraTermIndex(t, name)];
    e = e.WithCoefficient(e.coefficient() < 0.0 ? -value : value);
  } else {
    const rom::RomLawSpec* law = nullptr;
    const rom::RomParameterSpec* p = nullptr;
    rom::FindParameter(name, &law, &p);
    p->slot(t) = value;
  }
}

std::vector<std::string> FittableRomParameters(const Model& sc) {
  const RomTerrainConfig& t = sc.terrain();
  std::vector<std::string> names;
  // A coefficient set to zero is a piece the config leaves out (the depth gain of a constant drag); a fit relative
  // to its starting value could not move it anyway.
  for (const rom::RomLawSpec& law : rom::RomLawTable()) {
    if (!rom::IsEnabled(law, t)) continue;
    for (const rom::RomParameterSpec& p : law.parameters) {
      if ((p.in_use == nullptr || p.in_use(t)) && rom::ValueOf(p, t) > 0.0) names.push_back(rom::ParameterName(law, p));
    }
  }
  for (const rom::ExtraTerm& e : t.extra_terms) {
    if (e.coefficient() != 0.0) names.push_back(kExtraTerm + e.name());
  }
  if (sc.IsRobot()) {
    for (const RobotParameterSpec& r : RobotParameterTable()) {
      if (r.default_fit) names.push_back(r.name);
    }
  }
  return names;
}

std::vector<double> TenPercentChiSquares(const Dataset& data, const Model& model,
                                         const std::vector<std::string>& names) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> chi2(names.size(), kInf);
  std::vector<Resimulation> base;
  try {
    for (const TrialData& t : data.trials) base.push_back(Resimulate(t, model));  // once, for every parameter
  } catch (const std::exception&) {
    return chi2;
  }
  for (std::size_t k = 0; k < names.size(); ++k) {
    const double v = GetRomParameter(model, names[k]);
    Model changed = model;
    try {
      try {
        SetRomParameter(changed, names[k], 1.1 * v);
      } catch (const std::exception&) {
        SetRomParameter(changed, names[k], 0.9 * v);
      }
      double sum = 0.0;
      for (std::size_t j = 0; j < data.trials.size(); ++j) {
        const TrialData& t = data.trials[j];
        const Resimulation b = Resimulate(t, changed);
        std::vector<double> wa(t.samples()), wb(t.samples());
        for (std::size_t c = 0; c < t.channels.size(); ++c) {
          // Against the trial's noise, floored at the resolution a re-simulation reproduces a recording to, where
          // the recording has samples and as its noise model weighs them.
          const double sigma = data.scale[t.ids[c]] * std::max(t.noise[c], kResolution / data.scale[t.ids[c]]);
          WhitenedModel(data, t, c, base[j].channels[c], wa.data());
          WhitenedModel(data, t, c, b.channels[c], wb.data());
          for (std::size_t i = 0; i < t.samples(); ++i) sum += std::pow((wa[i] - wb[i]) / sigma, 2);
        }
      }
      chi2[k] = sum;
    } catch (const std::exception&) {
      // Neither change can be simulated: infinity, and the fit will say what is wrong.
    }
  }
  return chi2;
}

namespace {

Recalibration Solve(const Dataset& data, const Model& model, const std::vector<std::string>& names,
                    const FitSettings& settings, const MeasurementModel* measurement);

// A parameter whose 10 % change the recordings see this many times less than the most visible one's waits for the
// second stage [-].
constexpr double kWeakShare = 1e-2;

}  // namespace

Recalibration Recalibrate(const Dataset& data, const Model& model, const std::vector<std::string>& names,
                          const FitSettings& settings, const MeasurementModel* measurement) {
  if (data.trials.empty()) throw InvalidArgument("recalibration needs at least one trial");
  if (names.empty()) throw InvalidArgument("recalibration needs at least one parameter to fit");
  // A hop's parameters are seen very unequally (the spring and the bed's stiffness set the whole take-off; a drag's
  // depth gain barely moves it): fitted all at once from far away, the weak ones take the first steps' slack, run to
  // the ends of their ranges and leave the strong ones in a false minimum. The strong ones are fitted first, then
  // all from there.
  if (settings.staged && model.IsRobot() && !measurement && names.size() > 2) {
    const std::vector<double> chi2 = TenPercentChiSquares(data, model, names);
    const double strongest = *std::max_element(chi2.begin(), chi2.end());
    std::vector<std::string> strong;
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (chi2[i] >= kWeakShare * strongest) strong.push_back(names[i]);
    }
    if (strong.size() < names.size()) {
      const Recalibration first = Solve(data, model, strong, settings, nullptr);
      Recalibration all = Solve(data, first.scenario, names, settings, nullptr);
      all.evaluations += first.evaluations + 1 + static_cast<int>(names.size());
      all.iterations += first.iterations;
      all.nrmse_before = first.nrmse_before;
      all.channel_rss_before = first.channel_rss_before;
      // The ranges are the model's own, as an unstaged fit's would be.
      for (const std::string& n : names) {
        const double v = GetRomParameter(model, n), cap = UpperBound(n);
        all.bounds[n] = {v / kMaxFactor,
                         cap > 0.0 ? std::max(std::min(v * kMaxFactor, cap), v * (1.0 + 1e-9)) : v * kMaxFactor};
      }
      return all;
    }
  }
  return Solve(data, model, names, settings, measurement);
}

namespace {

Recalibration Solve(const Dataset& data, const Model& model, const std::vector<std::string>& names,
                    const FitSettings& settings, const MeasurementModel* measurement) {
  Coordinates coordinates;
  std::vector<double> x;
  for (const std::string& n : names) {
    const double v = GetRomParameter(model, n);
    if (!(v > 0.0))
      throw InvalidArgument("ROM parameter " + n + " = " + core::FormatNumber(v) +
                            " cannot start a fit: expected a positive value to fit relative to");
    const double cap = UpperBound(n);
    // The range spans kMaxFactor either way of the start, less what lies above a cap (a start at the cap keeps a
    // sliver above it, so that it is inside).
    const double hi = cap > 0.0 ? std::max(std::min(v * kMaxFactor, cap), v * (1.0 + 1e-9)) : v * kMaxFactor;
    coordinates.Add(v / kMaxFactor, hi);
    x.push_back(coordinates.Of(x.size(), v));
  }
  if (measurement) {
    core::RequireIn(measurement->name + " start", measurement->start + measurement->offset,
                    core::Interval{measurement->lo, measurement->hi, true, true});
    coordinates.Add(measurement->lo, measurement->hi);
    x.push_back(coordinates.Of(x.size(), measurement->start + measurement->offset));
  }
  const std::vector<std::size_t> offset = Offsets(data);
  const std::size_t m = offset.back();
  Recalibration out;
  for (std::size_t k = 0; k < names.size(); ++k) {
    out.bounds[names[k]] = {std::exp(coordinates.c[k] - coordinates.h[k]),
                            std::exp(coordinates.c[k] + coordinates.h[k])};
  }

  QuietSolverLog();
  auto* cost = new ceres::DynamicNumericDiffCostFunction<ModelResiduals, ceres::CENTRAL>(
      new ModelResiduals{&data, measurement, &offset, &model, &names, &coordinates, &out.evaluations},
      ceres::TAKE_OWNERSHIP, DiffOptions(model.IsRobot()));
  cost->AddParameterBlock(static_cast<int>(x.size()));
  cost->SetNumResiduals(static_cast<int>(m));
  ChannelSums(data, ScaledResiduals(data, offset, model, measurement, measurement ? measurement->start : 0.0),
              &out.channel_rss_before, &out.channel_count);
  ceres::Problem problem;
  problem.AddResidualBlock(cost, nullptr, x.data());
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = settings.max_iterations;
  options.function_tolerance = settings.function_tolerance;
  options.parameter_tolerance = 1e-10;
  options.logging_type = ceres::SILENT;
  // Contact and friction events make the cost piecewise smooth; at a kink the trust region collapses and Ceres
  // reports convergence short of the optimum. A fresh solve from there, with a fresh trust region, goes on until a
  // restart no longer lowers the cost.
  ceres::Solver::Summary summary;
  int iterations = 0;
  for (int solve = 0; solve <= settings.restarts; ++solve) {
    ceres::Solve(options, &problem, &summary);
    iterations += static_cast<int>(summary.iterations.size());
    if (!(summary.initial_cost - summary.final_cost > 1e-6 * summary.initial_cost)) break;
  }

  out.scenario = coordinates.Apply(model, names, x.data());
  for (std::size_t k = 0; k < names.size(); ++k) out.values[names[k]] = coordinates.Value(k, x[k]);
  const double value = measurement ? coordinates.Value(names.size(), x[names.size()]) - measurement->offset : 0.0;
  if (measurement) {
    out.values[measurement->name] = value;
    out.bounds[measurement->name] = {measurement->lo - measurement->offset, measurement->hi - measurement->offset};
  }
  ChannelSums(data, ScaledResiduals(data, offset, out.scenario, measurement, value), &out.channel_rss_after,
              &out.channel_count);
  out.iterations = iterations;
  auto nrmse = [m](const std::vector<double>& rss) {
    double sum = 0.0;
    for (double r : rss) sum += r;
    return std::sqrt(sum / static_cast<double>(m));
  };
  for (double r : out.channel_rss_after) out.cost_after += r;
  out.nrmse_before = nrmse(out.channel_rss_before);
  out.nrmse_after = nrmse(out.channel_rss_after);
  return out;
}

}  // namespace

}  // namespace granular_hopper::diagnosis
