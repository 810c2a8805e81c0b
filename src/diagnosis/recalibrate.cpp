#include "granular_hopper/diagnosis/recalibrate.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::diagnosis {

using core::InvalidArgument;

namespace {

// The field a parameter name stands for; const or not with the scenario.
template <typename Scenario>
auto Slot(Scenario& sc, const std::string& name) -> decltype(&sc.terrain.spring.stiffness_N_per_m) {
  auto& t = sc.terrain;
  if (name == "spring.stiffness") return &t.spring.stiffness_N_per_m;
  if (name == "damper.damping") return &t.damper.damping_Ns_per_m;
  if (name == "inertial.drag") return &t.inertial.drag_Ns2_per_m2;
  if (name == "inertial.depth_gain") return &t.inertial.depth_gain_Ns2_per_m3;
  if (name == "plasticity.unloading_stiffness") return &t.plasticity.unloading_stiffness_N_per_m;
  if (name == "friction.mu") return &t.friction.mu;
  throw InvalidArgument("ROM parameter '" + name +
                        "' is not one a recalibration can fit: expected spring.stiffness, damper.damping, "
                        "inertial.drag, inertial.depth_gain, plasticity.unloading_stiffness or friction.mu");
}

// What the model is fitted to: each trial's recorded channels, and each channel's scale, its largest recorded range
// over all trials (not per trial: a channel that barely moves in one trial, such as slip at 90 deg, would otherwise
// be all noise magnified to order one). Fixed for a fit, so built once, not on every evaluation of the cost.
struct Targets {
  const std::vector<AlignedTrial>* trials = nullptr;
  std::vector<std::vector<std::vector<double>>> recorded;  // [trial][channel][sample]
  std::vector<double> scale;                               // per channel
  std::size_t size = 0;                                    // residual count
};

Targets MakeTargets(const std::vector<AlignedTrial>& trials) {
  Targets t;
  t.trials = &trials;
  std::vector<double> range(4, 0.0);
  for (const AlignedTrial& a : trials) {
    t.recorded.push_back(Channels(a.position_m, a.terrain_N ? &*a.terrain_N : nullptr));
    for (std::size_t c = 0; c < t.recorded.back().size(); ++c) {
      const auto& v = t.recorded.back()[c];
      const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
      range[c] = std::max(range[c], *hi - *lo);
      t.size += v.size();
    }
  }
  for (double r : range) t.scale.push_back(r > 0.0 ? 1.0 / r : 1.0);
  return t;
}

// Residuals of one model against every trial, scaled as the targets say.
std::vector<double> ScaledResiduals(const Targets& t, const PlateScenario& model) {
  std::vector<double> out;
  out.reserve(t.size);
  for (std::size_t k = 0; k < t.trials->size(); ++k) {
    const AlignedTrial& a = (*t.trials)[k];
    const Resimulation sim = Resimulate(a, model);
    const auto simulated = Channels(sim.position_m, a.terrain_N ? &sim.terrain_N : nullptr);
    for (std::size_t c = 0; c < simulated.size(); ++c) {
      for (std::size_t i = 0; i < simulated[c].size(); ++i) {
        out.push_back(t.scale[c] * (t.recorded[k][c][i] - simulated[c][i]));
      }
    }
  }
  return out;
}

struct ModelResiduals {
  const Targets* targets;
  const PlateScenario* model;
  const std::vector<std::string>* names;
  bool operator()(double const* const* log_values, double* residuals) const {
    // A trial step (or a difference probe) the model refuses or cannot integrate is a step Ceres must not take;
    // exceptions must not unwind through the solver.
    try {
      PlateScenario sc = *model;
      for (std::size_t k = 0; k < names->size(); ++k) SetRomParameter(sc, (*names)[k], std::exp(log_values[0][k]));
      const std::vector<double> r = ScaledResiduals(*targets, sc);
      std::copy(r.begin(), r.end(), residuals);
      return true;
    } catch (const std::exception&) {
      return false;
    }
  }
};

// A fitted parameter stays within this factor of the model's value, either way [-].
constexpr double kMaxFactor = 1e3;

// The largest value a parameter may take (0: none): a friction coefficient is at most 2, as the friction law checks.
double UpperBound(const std::string& name) { return name == "friction.mu" ? 2.0 : 0.0; }

}  // namespace

double GetRomParameter(const PlateScenario& sc, const std::string& name) { return *Slot(sc, name); }

void SetRomParameter(PlateScenario& sc, const std::string& name, double value) {
  const double cap = UpperBound(name);
  core::RequireIn("ROM parameter " + name, value,
                  cap > 0.0 ? core::Interval{0.0, cap, true, false} : core::Interval::Positive(), "");
  *Slot(sc, name) = value;
}

std::vector<std::string> FittableRomParameters(const PlateScenario& sc) {
  const RomTerrainConfig& t = sc.terrain;
  std::vector<std::string> names;
  if (t.spring.enabled) names.push_back("spring.stiffness");
  if (t.damper.enabled) names.push_back("damper.damping");
  if (t.inertial.enabled) {
    names.push_back("inertial.drag");
    names.push_back("inertial.depth_gain");
  }
  if (t.plasticity.enabled) names.push_back("plasticity.unloading_stiffness");
  if (t.friction.enabled && t.friction.mode == "fixed") names.push_back("friction.mu");
  return names;
}

Recalibration Recalibrate(const std::vector<AlignedTrial>& trials, const PlateScenario& model,
                          const std::vector<std::string>& names) {
  if (trials.empty()) throw InvalidArgument("recalibration needs at least one trial");
  if (names.empty()) throw InvalidArgument("recalibration needs at least one parameter to fit");
  std::vector<double> x;
  for (const std::string& n : names) {
    const double v = GetRomParameter(model, n);
    if (!(v > 0.0))
      throw InvalidArgument("ROM parameter " + n + " = " + core::FormatNumber(v) + " cannot be fitted in log space");
    x.push_back(std::log(v));
  }
  const Targets targets = MakeTargets(trials);
  const std::size_t m = targets.size;
  Recalibration out;

  auto* cost = new ceres::DynamicNumericDiffCostFunction<ModelResiduals, ceres::CENTRAL>(
      new ModelResiduals{&targets, &model, &names});
  cost->AddParameterBlock(static_cast<int>(names.size()));
  cost->SetNumResiduals(static_cast<int>(m));
  ceres::Problem problem;
  problem.AddResidualBlock(cost, nullptr, x.data());
  for (std::size_t k = 0; k < names.size(); ++k) {
    const double reach = std::log(kMaxFactor);
    problem.SetParameterLowerBound(x.data(), static_cast<int>(k), x[k] - reach);
    const double cap = UpperBound(names[k]);
    problem.SetParameterUpperBound(x.data(), static_cast<int>(k),
                                   cap > 0.0 ? std::min(x[k] + reach, std::log(cap)) : x[k] + reach);
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 100;
  options.function_tolerance = 1e-10;
  options.parameter_tolerance = 1e-10;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);

  out.scenario = model;
  for (std::size_t k = 0; k < names.size(); ++k) {
    out.values[names[k]] = std::exp(x[k]);
    SetRomParameter(out.scenario, names[k], std::exp(x[k]));
  }
  out.iterations = static_cast<int>(summary.iterations.size());
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  // Ceres' cost is half the sum of squared residuals: the NRMSE before and after without simulating again.
  out.nrmse_before = std::sqrt(2.0 * summary.initial_cost / static_cast<double>(m));
  out.nrmse_after = std::sqrt(2.0 * summary.final_cost / static_cast<double>(m));
  return out;
}

}  // namespace granular_hopper::diagnosis
