#include "granular_hopper/dem/contact_laws.h"

#include <map>
#include <mutex>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::dem {

using core::Interval;
using core::RequireIn;

HertzNormal::HertzNormal(double E, double nu) : E_(E), nu_(nu) {
  RequireIn("HertzNormal youngs_modulus", E, Interval::Positive(), "Pa");
  RequireIn("HertzNormal poisson_ratio", nu, Interval{-1.0, 0.5, true, true});
}

namespace {

// Dimensionless Hertz-Tsuji impact: x'' = -x^1.5 - alpha x^0.25 x', x(0) = 0, x'(0) = 1, with the force clamped
// at zero (no attraction). Returns the exit speed, i.e. the restitution. RK4 on a fine fixed step.
double SimulateRestitution(double alpha) {
  auto accel = [alpha](double x, double v) {
    if (x <= 0.0) return 0.0;
    const double root = std::sqrt(x);
    return std::min(0.0, -x * root - alpha * std::sqrt(root) * v);
  };
  double x = 0.0, v = 1.0;
  const double h = 2e-4;  // the undamped contact lasts about 3.2 time units
  for (int i = 0; i < 2000000; ++i) {
    const double k1x = v, k1v = accel(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = accel(x + h * k3x, v + h * k3v);
    const double x_next = x + h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double v_next = v + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (x_next <= 0.0 && i > 0) return -v_next;
    x = x_next;
    v = v_next;
    // Once the clamped force is zero and the body moves out it coasts: the exit speed is already known.
    if (v < 0.0 && accel(x, v) == 0.0) return -v;
  }
  return 0.0;  // never left: fully damped
}

}  // namespace

double RestitutionDamping::RestitutionForAlpha(double alpha) { return SimulateRestitution(alpha); }

double RestitutionDamping::AlphaForRestitution(double e) {
  // Below ~0.01 the damping needed grows without bound and the explicit step would have to shrink with it.
  RequireIn("RestitutionDamping restitution", e, Interval::Closed(0.01, 1.0));
  if (e == 1.0) return 0.0;
  // Each answer costs ~100 simulated impacts, and every law built and every spec validated asks again for the
  // same few restitutions: they are kept.
  static std::mutex mutex;
  static std::map<double, double> known;
  {
    std::lock_guard<std::mutex> lock(mutex);
    const auto it = known.find(e);
    if (it != known.end()) return it->second;
  }
  double lo = 0.0, hi = 1.0;
  while (SimulateRestitution(hi) > e) hi *= 2.0;  // restitution falls monotonically with alpha
  for (int i = 0; i < 60 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (SimulateRestitution(mid) > e ? lo : hi) = mid;
  }
  const double alpha = 0.5 * (lo + hi);
  std::lock_guard<std::mutex> lock(mutex);
  known.emplace(e, alpha);
  return alpha;
}

RestitutionDamping::RestitutionDamping(double e) : e_(e), alpha_(AlphaForRestitution(e)) {}

MindlinTangential::MindlinTangential(double mu, double x_t) : mu_(mu), x_t_(x_t) {
  RequireIn("MindlinTangential friction", mu, Interval::Closed(0.0, 10.0));
  RequireIn("MindlinTangential damping_ratio", x_t, Interval::Closed(0.0, 10.0));
}

SdsRolling::SdsRolling(double k, double g, double mu) : k_(k), g_(g), mu_(mu) {
  RequireIn("SdsRolling stiffness", k, Interval::Positive(), "N/m");
  RequireIn("SdsRolling damping", g, Interval::NonNegative(), "N s/m");
  RequireIn("SdsRolling friction", mu, Interval::Closed(0.0, 10.0));
}

ContactModel::ContactModel(HertzNormal n, RestitutionDamping d, MindlinTangential t, std::optional<SdsRolling> r)
    : normal(n), damping(d), tangential(t), rolling(r) {
  four_thirds_E_eff = 4.0 / 3.0 * normal.EffectiveModulus();
  eight_G_eff = 8.0 * normal.EffectiveShearModulus();
  alpha = damping.alpha();
  mu = tangential.friction();
  x_t = tangential.damping_ratio();
  k_roll = rolling ? rolling->stiffness_N_per_m() : 0.0;
  gamma_roll = rolling ? rolling->damping_Ns_per_m() : 0.0;
  mu_roll = rolling ? rolling->friction() : 0.0;
}

double RayleighTimeStep(double radius_m, double density_kg_m3, const HertzNormal& normal) {
  RequireIn("grain radius", radius_m, Interval::Positive(), "m");
  RequireIn("grain density", density_kg_m3, Interval::Positive(), "kg/m^3");
  const double nu = normal.poisson_ratio();
  return 3.14159265358979323846 * radius_m * std::sqrt(density_kg_m3 / normal.ShearModulus()) / (0.1631 * nu + 0.8766);
}

}  // namespace granular_hopper::dem
