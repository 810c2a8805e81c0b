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

// The recorded channels of a trial: depth, slip and, when recorded, the bed's normal and tangential force.
std::vector<std::vector<double>> RecordedChannels(const AlignedTrial& a, const std::vector<Eigen::Vector3d>& pos,
                                                  const std::vector<Eigen::Vector3d>* terrain) {
  std::vector<std::vector<double>> c(terrain ? 4 : 2);
  for (std::size_t i = 0; i < a.t_s.size(); ++i) {
    c[0].push_back(-pos[i].z());
    c[1].push_back(pos[i].x());
    if (terrain) {
      c[2].push_back((*terrain)[i].z());
      c[3].push_back((*terrain)[i].x());
    }
  }
  return c;
}

// Residuals of one model against every trial. Each channel is scaled by its largest recorded range over all trials
// (not per trial: a channel that barely moves in one trial, such as slip at 90 deg, would otherwise be all noise
// magnified to order one).
std::vector<double> ScaledResiduals(const std::vector<AlignedTrial>& trials, const PlateScenario& model) {
  std::vector<double> range(4, 0.0);
  for (const AlignedTrial& a : trials) {
    const auto real = RecordedChannels(a, a.position_m, a.terrain_N ? &*a.terrain_N : nullptr);
    for (std::size_t c = 0; c < real.size(); ++c) {
      const auto [lo, hi] = std::minmax_element(real[c].begin(), real[c].end());
      range[c] = std::max(range[c], *hi - *lo);
    }
  }
  std::vector<double> out;
  for (const AlignedTrial& a : trials) {
    const Resimulation sim = Resimulate(a, model);
    const auto real = RecordedChannels(a, a.position_m, a.terrain_N ? &*a.terrain_N : nullptr);
    const auto simulated = RecordedChannels(a, sim.position_m, a.terrain_N ? &sim.terrain_N : nullptr);
    for (std::size_t c = 0; c < real.size(); ++c) {
      const double scale = range[c] > 0.0 ? 1.0 / range[c] : 1.0;
      for (std::size_t i = 0; i < real[c].size(); ++i) out.push_back(scale * (real[c][i] - simulated[c][i]));
    }
  }
  return out;
}

double Rms(const std::vector<double>& r) {
  double s = 0.0;
  for (double v : r) s += v * v;
  return r.empty() ? 0.0 : std::sqrt(s / static_cast<double>(r.size()));
}

struct ModelResiduals {
  const std::vector<AlignedTrial>* trials;
  const PlateScenario* model;
  const std::vector<std::string>* names;
  bool operator()(double const* const* log_values, double* residuals) const {
    // A trial step (or a difference probe) the model refuses or cannot integrate is a step Ceres must not take;
    // exceptions must not unwind through the solver.
    try {
      PlateScenario sc = *model;
      for (std::size_t k = 0; k < names->size(); ++k) SetRomParameter(sc, (*names)[k], std::exp(log_values[0][k]));
      const std::vector<double> r = ScaledResiduals(*trials, sc);
      std::copy(r.begin(), r.end(), residuals);
      return true;
    } catch (const std::exception&) {
      return false;
    }
  }
};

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

double ModelNrmse(const std::vector<AlignedTrial>& trials, const PlateScenario& model) {
  return Rms(ScaledResiduals(trials, model));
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
  const std::size_t m = ScaledResiduals(trials, model).size();
  Recalibration out;
  out.nrmse_before = ModelNrmse(trials, model);

  auto* cost = new ceres::DynamicNumericDiffCostFunction<ModelResiduals, ceres::CENTRAL>(
      new ModelResiduals{&trials, &model, &names});
  cost->AddParameterBlock(static_cast<int>(names.size()));
  cost->SetNumResiduals(static_cast<int>(m));
  ceres::Problem problem;
  problem.AddResidualBlock(cost, nullptr, x.data());
  for (std::size_t k = 0; k < names.size(); ++k) {
    problem.SetParameterLowerBound(x.data(), static_cast<int>(k), x[k] - std::log(1e3));
    const double cap = UpperBound(names[k]);
    problem.SetParameterUpperBound(x.data(), static_cast<int>(k),
                                   cap > 0.0 ? std::min(x[k] + std::log(1e3), std::log(cap)) : x[k] + std::log(1e3));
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
  out.nrmse_after = ModelNrmse(trials, out.scenario);
  return out;
}

}  // namespace granular_hopper::diagnosis
