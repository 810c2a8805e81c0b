#include "granular_hopper/diagnosis/discovery.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/diagnosis/compare.h"
#include "granular_hopper/diagnosis/recalibrate.h"
#include "granular_hopper/rom/rom_plate.h"
#include "granular_hopper/rom/terrain_config.h"

namespace granular_hopper::diagnosis {

using rom::Feature;
using rom::TermDirection;

const std::vector<KnownEffect>& KnownEffects() {
  using F = Feature;
  static const std::vector<KnownEffect> effects{
      {"unloading_loss",
       "plastic_deformation",
       "a depth-set resistance in one direction of motion only: the bed does not give back on withdrawal what it "
       "resisted on loading (permanent deformation)",
       TermDirection::kNormal,
       {{F::kDepth}, {F::kMaxDepth}},
       true},
      {"viscous_damping",
       "viscous_damping",
       "resistance proportional to the intrusion speed",
       TermDirection::kNormal,
       {{F::kVIn}}},
      {"velocity_squared_drag",
       "velocity_squared_drag",
       "inertial drag: momentum handed to the grains ahead, growing with the square of the speed",
       TermDirection::kNormal,
       {{F::kVIn, F::kAbsVIn}}},
      {"depth_dependent_resistance",
       "depth_dependent_resistance",
       "quasi-static bearing resistance growing with depth (hydrostatic-like)",
       TermDirection::kNormal,
       {{F::kDepth}}},
      {"nonlinear_stiffening",
       "depth_dependent_resistance",
       "bearing resistance growing faster than the depth (compaction hardening)",
       TermDirection::kNormal,
       {{F::kDepth, F::kDepth}, {F::kDepth, F::kMaxDepth}}},
      {"depth_dependent_drag",
       "velocity_squared_drag",
       "inertial drag growing with depth (more grains set in motion deeper down)",
       TermDirection::kNormal,
       {{F::kDepth, F::kVIn, F::kAbsVIn}, {F::kMaxDepth, F::kVIn, F::kAbsVIn}}},
      {"depth_dependent_damping",
       "viscous_damping",
       "viscous resistance growing with depth",
       TermDirection::kNormal,
       {{F::kDepth, F::kVIn}, {F::kMaxDepth, F::kVIn}}},
      {"added_mass",
       "added_mass",
       "co-moving grains whose mass grows with depth",
       TermDirection::kNormal,
       {{F::kAccelIn, F::kDepth}, {F::kAccelIn, F::kMaxDepth}}},
      {"constant_added_mass",
       "added_mass",
       "a co-moving grain mass independent of depth",
       TermDirection::kNormal,
       {{F::kAccelIn}}},
      {"yield_threshold",
       "",
       "a constant bearing resistance once in the bed (cohesion, a yield stress)",
       TermDirection::kNormal,
       {{}, {F::kSignVIn}}},
      {"hysteretic_resistance",
       "",
       "a rate-independent resistance growing with depth that reverses with the motion",
       TermDirection::kNormal,
       {{F::kDepth, F::kSignVIn}, {F::kMaxDepth, F::kSignVIn}}},
      {"crater_memory",
       "plastic_deformation",
       "resistance set by the deepest point reached (the crater the bed keeps)",
       TermDirection::kNormal,
       {{F::kMaxDepth}}},
      {"rate_dependent_friction",
       "",
       "tangential resistance growing with the slip speed",
       TermDirection::kTangential,
       {{F::kVSlip}, {F::kVSlip, F::kAbsVSlip}, {F::kVIn}, {F::kVIn, F::kAbsVIn}}},
      {"bulldozing",
       "",
       "resistance of the grains piled ahead of the plate, growing with depth",
       TermDirection::kTangential,
       {{F::kDepth, F::kSignVSlip},
        {F::kDepth, F::kDepth, F::kSignVSlip},
        {F::kMaxDepth, F::kSignVSlip},
        {F::kDepth, F::kVSlip},
        {F::kDepth},
        {F::kDepth, F::kSignVIn}}},
      {"constant_tangential_resistance",
       "",
       "a constant resistance to sliding once in the bed",
       TermDirection::kTangential,
       {{F::kSignVSlip}, {}, {F::kSignVIn}}},
  };
  return effects;
}

namespace {

bool Dimensionless(Feature f) {
  return *rom::SpecOf(f).unit == '\0' && f != Feature::kSignVIn && f != Feature::kSignVSlip;
}

std::multiset<Feature> Shape(const std::vector<Feature>& features) {
  std::multiset<Feature> s;
  for (Feature f : features) {
    if (!Dimensionless(f)) s.insert(f);
  }
  return s;
}

}  // namespace

std::string NameOf(const rom::ExtraTerm& term) {
  const auto shape = Shape(term.features());
  for (const KnownEffect& e : KnownEffects()) {
    if (e.direction != term.direction()) continue;
    if (e.one_phase_only && term.acts_moving_in() == term.acts_moving_out()) continue;
    for (const auto& s : e.shapes) {
      if (Shape(s) == shape) return e.name;
    }
  }
  return "unnamed";
}

std::string FamilyOf(const std::string& term) {
  for (const KnownEffect& e : KnownEffects()) {
    if (term == e.name) return *e.family ? e.family : e.name;
  }
  return term;
}

std::string LibraryColumn::Label() const {
  std::string s = std::string(rom::DirectionName(direction)) + ":";
  if (features.empty()) s += "1";
  for (std::size_t i = 0; i < features.size(); ++i) s += (i ? "*" : "") + std::string(rom::SpecOf(features[i]).name);
  if (!(moving_in && moving_out)) s += moving_in ? "@moving_in" : "@moving_out";
  return s;
}

std::vector<LibraryColumn> FeatureLibrary() {
  using F = Feature;
  const std::vector<std::vector<F>> normal{{},
                                           {F::kDepth},
                                           {F::kDepth, F::kDepth},
                                           {F::kMaxDepth},
                                           {F::kVIn},
                                           {F::kVIn, F::kAbsVIn},
                                           {F::kDepth, F::kVIn},
                                           {F::kDepth, F::kVIn, F::kAbsVIn},
                                           {F::kMaxDepth, F::kVIn, F::kAbsVIn},
                                           {F::kAccelIn},
                                           {F::kAccelIn, F::kDepth},
                                           {F::kSignVIn},
                                           {F::kDepth, F::kSignVIn}};
  const std::vector<std::vector<F>> tangential{{F::kSignVSlip},
                                               {F::kVSlip},
                                               {F::kVSlip, F::kAbsVSlip},
                                               {F::kDepth, F::kSignVSlip},
                                               {F::kDepth, F::kVSlip},
                                               {F::kDepth, F::kDepth, F::kSignVSlip},
                                               {F::kMaxDepth, F::kSignVSlip}};
  std::vector<LibraryColumn> lib;
  auto add = [&](const std::vector<std::vector<F>>& shapes, TermDirection d) {
    for (const auto& shape : shapes) {
      for (int angle = 0; angle < 3; ++angle) {
        std::vector<F> f = shape;
        if (angle == 1) f.push_back(F::kSinAngle);
        if (angle == 2) f.push_back(F::kCosAngle);
        if (f.size() > 4) continue;
        for (int phase = 0; phase < 3; ++phase) lib.push_back({f, d, phase != 2, phase != 1});
      }
    }
  };
  add(normal, TermDirection::kNormal);
  add(tangential, TermDirection::kTangential);
  return lib;
}

namespace {

// Local quadratic least squares over [i - h, i + h] (clipped at the ends): value, first and second derivative.
struct Jet {
  double x = 0.0, dx = 0.0, ddx = 0.0;
};
std::vector<Jet> Smooth(const std::vector<double>& x, double dt, int h) {
  const int n = static_cast<int>(x.size());
  std::vector<Jet> out(x.size());
  for (int i = 0; i < n; ++i) {
    const int lo = std::max(0, i - h), hi = std::min(n - 1, i + h);
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (int j = lo; j <= hi; ++j) {
      const double t = (j - i) * dt;
      const Eigen::Vector3d phi(1.0, t, t * t);
      A += phi * phi.transpose();
      b += phi * x[j];
    }
    const Eigen::Vector3d c = A.ldlt().solve(b);
    out[i] = {c[0], c[1], 2.0 * c[2]};
  }
  return out;
}

// A smooth bump with compact support of half-width w around tc, and its second derivative: (1 - r^2)^4.
double Bump(double t, double tc, double w) {
  const double r = (t - tc) / w;
  return std::abs(r) < 1.0 ? std::pow(1.0 - r * r, 4) : 0.0;
}
double BumpSecond(double t, double tc, double w) {
  const double r = (t - tc) / w;
  if (std::abs(r) >= 1.0) return 0.0;
  const double q = 1.0 - r * r;
  // d2/dt2 (1 - r^2)^4 = (8/w^2) (1 - r^2)^2 (7 r^2 - 1)
  return 8.0 / (w * w) * q * q * (7.0 * r * r - 1.0);
}

// Smoothing half-widths [samples] for the state the features see: enough to keep a 1 mm noise from dominating a
// velocity, short against a 0.1 s drive.
constexpr int kStateHalfWidth = 6;
constexpr int kAccelHalfWidth = 12;
// Below this axis speed the plate may be sticking, where friction is undetermined [m/s].
constexpr double kMovingSpeed = 0.02;
// Test functions: half-width and spacing [s].
constexpr double kBumpHalfWidth = 0.012;
constexpr double kBumpSpacing = 0.008;

// The model's force on the plate along the axis at each recorded (smoothed) state, friction at its cap against the
// motion: the equation error the regression explains.
std::vector<double> ModelAxisForce(const PlateScenario& model, double angle_rad, const std::vector<Jet>& state,
                                   const std::vector<Jet>& accel) {
  const double sin_a = std::sin(angle_rad), cos_a = std::cos(angle_rad);
  rom::RomTerrain terrain(rom::MakeRomTerrainLaws(model.terrain));
  const double mu = terrain.Mu(angle_rad);
  std::vector<double> out(state.size());
  for (std::size_t i = 0; i < state.size(); ++i) {
    const double v = state[i].dx;
    const rom::BedLoad load = rom::BedLoadAt(terrain, angle_rad, state[i].x, v);
    const double friction = std::abs(v) > kMovingSpeed ? -std::copysign(mu * load.normal.total_N * cos_a, v) : 0.0;
    out[i] = load.axis_force_N - load.axis_mass_kg * accel[i].ddx + friction;
    terrain.Update(state[i].x * sin_a);
  }
  return out;
}

// The log-likelihood (in units of ln n) a column's every extra factor must earn in the forward selection.
constexpr double kComplexityCost = 2.0;
// A selected column is kept in the candidate when it carries at least this share of the strongest one's part.
constexpr double kMinShare = 0.1;
// In words, what a force residual is from: the recorded force where there is one, the estimate elsewhere.
std::string ForceSource(bool any_recorded, const std::string& recorded, bool any_estimated,
                        const std::string& estimated) {
  if (any_recorded && any_estimated) return recorded + ", and " + estimated + " where none is recorded";
  return any_recorded ? recorded : any_estimated ? estimated : "";
}

// A hop's foot force residual [N]: from the recorded foot wrench against the model's (normal and tangential, every
// sample of every hop that records it), or, for a hop without it that records an IMU, by inverse dynamics of the body:
// the robot's mass times the recorded acceleration less the model's (the leg's own inertia relative to the body
// neglected: a few percent of the mass). The pooled noise of those rows goes to *sigma_rms. Empty when neither is
// recorded: a pose differentiated twice is too noisy to give the bed's force over a stance of ~20 samples.
std::vector<double> FootForceResidual(const Dataset& data, const Model& model, double* sigma_rms, std::string* source) {
  std::vector<double> out;
  bool any_wrench = false, any_imu = false;
  double ss = 0.0, count = 0.0;
  const double mass = model.robot_params().model.TotalMass();
  for (const TrialData& t : data.trials) {
    std::vector<std::size_t> wrench, imu;
    for (std::size_t c = 0; c < t.ids.size(); ++c) {
      const std::string name = data.table()[t.ids[c]].name;
      if (name == "foot_normal" || name == "foot_tangential") wrench.push_back(c);
      if (name == "imu_accel_x" || name == "imu_accel_z") imu.push_back(c);
    }
    const bool by_wrench = !wrench.empty();
    const std::vector<std::size_t>& cols = by_wrench ? wrench : imu;
    if (cols.empty()) continue;
    (by_wrench ? any_wrench : any_imu) = true;
    const double per = by_wrench ? 1.0 : mass;  // N per unit of the channel
    const Resimulation sim = Resimulate(t, model);
    std::vector<double> r(t.samples());
    for (std::size_t c : cols) {
      RawResidual(t, c, sim.channels[c], r.data());
      for (std::size_t i = 0; i < t.samples(); ++i) {
        if (t.present[c][i]) out.push_back(per * r[i]);
      }
      ss += per * per * t.noise[c] * t.noise[c];
      ++count;
    }
  }
  *sigma_rms = count > 0.0 ? std::sqrt(ss / count) : 0.0;
  *source = ForceSource(any_wrench, "the recorded foot wrench against the model's", any_imu,
                        "the robot's mass times the IMU's acceleration against the model's (the leg's inertia "
                        "relative to the body neglected)");
  return out;
}

// Relative step of the existing parameters' sensitivities (a hop's, coarser: see DiffOptions in recalibrate.cpp).
constexpr double kSensitivityStep = 1e-3, kHopSensitivityStep = 1e-2;
// A library column's probe force where its features are typical [N]: small against the bed's hundreds of newtons
// (the response stays linear), large against round-off.
constexpr double kProbeForceN = 2.0;

}  // namespace

namespace {

// The bed's force residual as an estimate in newtons, for the report: the weak form of each trial's axis equation
// against smooth test functions (integrating by parts moves the pose's second derivative onto the test function, so
// the pose is never differentiated twice), from /plate/terrain_wrench when recorded, else by inverse dynamics
// (m a - drive - m g), minus the model's force at the recorded (smoothed) states. Test functions whose support
// leaves the bed or where the plate stops are dropped. Returns the residual per test function [N s] and sets the
// noise the recordings' own noise would give it.
std::vector<double> WeakForceResidual(const Dataset& data, const PlateScenario& model, double* sigma_rms,
                                      std::string* source) {
  const double m = model.plate.mass_kg, g = model.simulation.gravity_mps2;
  std::vector<double> out;
  double ss = 0.0;
  bool any_wrench = false, any_pose = false;
  for (const TrialData& t : data.trials) {
    const AlignedTrial& a = t.aligned;
    const double th = t.angle_rad, sin_a = std::sin(th), cos_a = std::cos(th);
    const std::size_t n = a.t_s.size();
    const double dt = n > 1 ? a.t_s[1] - a.t_s[0] : 1e-3;
    std::vector<double> s(n);
    for (std::size_t i = 0; i < n; ++i) s[i] = a.position_m[i].x() * cos_a - a.position_m[i].z() * sin_a;
    const auto state = Smooth(s, dt, kStateHalfWidth);
    const auto accel = Smooth(s, dt, kAccelHalfWidth);
    const std::vector<double> model_N = ModelAxisForce(model, th, state, accel);
    std::vector<bool> usable(n);
    for (std::size_t i = 0; i < n; ++i) usable[i] = state[i].x * sin_a > 0.0 && std::abs(state[i].dx) > kMovingSpeed;
    const double sigma_s = std::hypot(t.noise[0] * sin_a, t.noise[1] * cos_a);
    const double sigma_f = t.has_terrain() ? std::hypot(t.noise[2] * sin_a, t.noise[3] * cos_a) : 0.0;
    (t.has_terrain() ? any_wrench : any_pose) = true;
    const double w = kBumpHalfWidth;
    for (double tc = a.t_s.front() + w; tc + w <= a.t_s.back(); tc += kBumpSpacing) {
      bool ok = true;
      double y = 0.0, s_phi2 = 0.0, s_phi = 0.0, s_w = 0.0;
      for (std::size_t i = 0; i < n && ok; ++i) {
        const double phi = Bump(a.t_s[i], tc, w);
        if (phi == 0.0) continue;
        if (!usable[i]) ok = false;
        const double phi2 = BumpSecond(a.t_s[i], tc, w);
        const double known = a.command_N[i].norm() + m * g * sin_a + model_N[i];
        if (t.has_terrain()) {
          const Eigen::Vector3d& f = (*a.terrain_N)[i];
          y += (f.x() * cos_a - f.z() * sin_a - model_N[i]) * phi * dt;
        } else {
          y += (m * s[i] * phi2 - known * phi) * dt;
        }
        s_phi2 += phi2 * phi2 * dt * dt;
        s_phi += phi * phi * dt * dt;
        s_w += phi * dt;
      }
      if (!ok || !(s_w > 0.0)) continue;
      // Per unit weight of the test function: a force [N].
      out.push_back(y / s_w);
      const double sy = (t.has_terrain() ? sigma_f * std::sqrt(s_phi) : m * sigma_s * std::sqrt(s_phi2)) / s_w;
      ss += sy * sy;
    }
  }
  *sigma_rms = out.empty() ? 0.0 : std::sqrt(ss / static_cast<double>(out.size()));
  *source = ForceSource(any_wrench, "the recorded terrain wrench against the model's force", any_pose,
                        "inverse dynamics of the plate's pose (m a - drive - m g) against the model's force");
  return out;
}

// What the regression explains: per trial, the recorded channels' residual against the model (scaled as the fits
// scale them), and the response of those channels to each library column per unit coefficient and to each existing
// parameter per unit relative change. This is the recordings' own noise in the rows (white, known): regressing an
// estimated force instead puts the pose noise through the model's velocity-dependent laws (errors in variables),
// which buries effects of a few newtons.
struct TrialRows {
  std::vector<double> y;
  std::vector<std::vector<double>> column;  // per library column
  std::vector<std::vector<double>> forced;  // per existing parameter
};

// A model's channels as the fits compare them (scaled, at the recorded samples, whitened), stacked channel by channel.
std::vector<double> Stacked(const Dataset& d, const TrialData& t, const Resimulation& sim) {
  std::vector<double> out(t.samples() * sim.channels.size());
  for (std::size_t j = 0; j < sim.channels.size(); ++j) WhitenedModel(d, t, j, sim.channels[j], &out[j * t.samples()]);
  return out;
}

// A hop's foot states from its sole centre's path: depth below the surface, velocity into the bed and along it, and the
// intrusion angle of that motion (what the robot's ROM laws see).
std::vector<std::pair<rom::ContactState, double>> FootStatesOf(const Resimulation& sim, double dt) {
  const std::size_t n = sim.position_m.size();
  std::vector<std::pair<rom::ContactState, double>> out(n);
  double deepest = 0.0;
  auto vz = [&](std::size_t i) {
    const std::size_t lo = i > 0 ? i - 1 : 0, hi = std::min(n - 1, i + 1);
    return -(sim.position_m[hi].z() - sim.position_m[lo].z()) / (static_cast<double>(hi - lo) * dt);
  };
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t lo = i > 0 ? i - 1 : 0, hi = std::min(n - 1, i + 1);
    rom::ContactState& c = out[i].first;
    c.depth_m = -sim.position_m[i].z();
    deepest = std::max(deepest, c.depth_m);
    c.max_depth_m = deepest;
    c.v_in_mps = vz(i);
    c.v_slip_mps = (sim.position_m[hi].x() - sim.position_m[lo].x()) / (static_cast<double>(hi - lo) * dt);
    c.angle_rad = std::atan2(std::abs(c.v_in_mps), std::abs(c.v_slip_mps));
    c.sin_angle = std::sin(c.angle_rad);
    c.cos_angle = std::cos(c.angle_rad);
    out[i].second = i > 0 && i + 1 < n ? (vz(i + 1) - vz(i - 1)) / (2.0 * dt) : 0.0;
  }
  return out;
}

// Feature values along a simulated trajectory (noise-free: finite differences of the simulation's own positions).
std::vector<std::pair<rom::ContactState, double>> StatesOf(const Resimulation& sim, double angle_rad, double dt,
                                                           bool hop) {
  if (hop) return FootStatesOf(sim, dt);
  const double sin_a = std::sin(angle_rad), cos_a = std::cos(angle_rad);
  const std::size_t n = sim.position_m.size();
  std::vector<double> s(n);
  for (std::size_t i = 0; i < n; ++i) s[i] = sim.position_m[i].x() * cos_a - sim.position_m[i].z() * sin_a;
  std::vector<std::pair<rom::ContactState, double>> out(n);
  double deepest = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t lo = i > 0 ? i - 1 : 0, hi = std::min(n - 1, i + 1);
    const double v = (s[hi] - s[lo]) / (static_cast<double>(hi - lo) * dt);
    const double a = n > 2 && i > 0 && i + 1 < n ? (s[i + 1] - 2.0 * s[i] + s[i - 1]) / (dt * dt) : 0.0;
    rom::ContactState& c = out[i].first;
    c.depth_m = s[i] * sin_a;
    deepest = std::max(deepest, c.depth_m);
    c.max_depth_m = deepest;
    c.v_in_mps = v * sin_a;
    c.v_slip_mps = v * cos_a;
    c.angle_rad = angle_rad;
    c.sin_angle = sin_a;
    c.cos_angle = cos_a;
    out[i].second = a * sin_a;
  }
  return out;
}

std::vector<TrialRows> SensitivityRows(const Dataset& data, const Model& model,
                                       const std::vector<std::string>& existing,
                                       const std::vector<LibraryColumn>& library, int* simulations) {
  std::vector<TrialRows> out(data.trials.size());
  for (std::size_t k = 0; k < data.trials.size(); ++k) {
    const TrialData& t = data.trials[k];
    const Resimulation base = Resimulate(t, model);
    const std::vector<double> base_y = Stacked(data, t, base);
    std::vector<double> recorded(t.samples() * t.channels.size());
    for (std::size_t j = 0; j < t.channels.size(); ++j) WhitenedRecording(data, t, j, &recorded[j * t.samples()]);
    TrialRows& r = out[k];
    r.y.resize(recorded.size());
    for (std::size_t i = 0; i < recorded.size(); ++i) r.y[i] = recorded[i] - base_y[i];
    const double dt = t.samples() > 1 ? t.aligned.t_s[1] - t.aligned.t_s[0] : 1e-3;
    const auto states = StatesOf(base, t.angle_rad, dt, t.is_hop());
    r.column.assign(library.size(), std::vector<double>(recorded.size(), 0.0));
    r.forced.assign(existing.size(), std::vector<double>(recorded.size(), 0.0));
#pragma omp parallel for schedule(dynamic)
    for (std::size_t j = 0; j < library.size() + existing.size(); ++j) {
      try {
        Model probe = model;
        double per = 1.0;
        if (j < library.size()) {
          // A probe whose force is about kProbeForceN where the feature product is typical along this trial.
          const LibraryColumn& c = library[j];
          // An angle factor that vanishes at this trial's angle (cos at 90 deg) makes the column nothing here; a
          // probe scaled up to a typical force would be all rounding error, and a stiff one.
          double angle_factor = 1.0;
          for (rom::Feature f : c.features) {
            if (f == rom::Feature::kSinAngle) angle_factor *= std::abs(std::sin(t.angle_rad));
            if (f == rom::Feature::kCosAngle) angle_factor *= std::abs(std::cos(t.angle_rad));
          }
          if (angle_factor < 1e-6) continue;
          const rom::ExtraTerm unit("probe", c.direction, c.features, 1.0, c.moving_in, c.moving_out);
          double ss = 0.0;
          std::size_t n = 0;
          for (const auto& [cs, a_in] : states) {
            if (!(cs.depth_m > 0.0)) continue;
            double v = unit.Evaluate(cs);
            if (unit.inertial()) v *= a_in;
            ss += v * v;
            ++n;
          }
          const double typical = n ? std::sqrt(ss / static_cast<double>(n)) : 0.0;
          if (!(typical > 0.0)) continue;
          per = kProbeForceN / typical;
          probe.terrain().extra_terms.push_back(unit.WithCoefficient(per));
        } else {
          const std::string& p = existing[j - library.size()];
          const double v = GetRomParameter(model, p);
          const double step = model.IsRobot() ? kHopSensitivityStep : kSensitivityStep;
          try {
            SetRomParameter(probe, p, v * (1.0 + step));
            per = step;
          } catch (const std::exception&) {
            SetRomParameter(probe, p, v * (1.0 - step));
            per = -step;
          }
        }
        const std::vector<double> y = Stacked(data, t, Resimulate(t, probe));
        std::vector<double>& col = j < library.size() ? r.column[j] : r.forced[j - library.size()];
        for (std::size_t i = 0; i < y.size(); ++i) col[i] = (y[i] - base_y[i]) / per;
      } catch (const std::exception&) {
        // A probe the model cannot integrate (an inertial term that leaves no mass) gives no column.
      }
    }
    // Only the slots that hold a sample are rows of the regression.
    std::vector<std::size_t> rows;
    for (std::size_t j = 0; j < t.channels.size(); ++j) {
      for (std::size_t i = 0; i < t.samples(); ++i) {
        if (t.present[j][i]) rows.push_back(j * t.samples() + i);
      }
    }
    if (rows.size() < r.y.size()) {
      auto compact = [&](std::vector<double>& v) {
        for (std::size_t k = 0; k < rows.size(); ++k) v[k] = v[rows[k]];
        v.resize(rows.size());
      };
      compact(r.y);
      for (auto& col : r.column) compact(col);
      for (auto& col : r.forced) compact(col);
    }
    if (simulations) *simulations += static_cast<int>(1 + library.size() + existing.size());
  }
  return out;
}

struct Selection {
  std::vector<std::size_t> columns;
  Eigen::VectorXd coefficients;
  double rss_before = 0.0, rss_after = 0.0;
};

// Forward selection under BIC (unknown variance): add the column that lowers the residual sum of squares most, while
// it lowers BIC by more than min_delta_bic.
Selection Forward(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const std::vector<double>& complexity,
                  std::size_t max_features, double min_delta_bic) {
  Selection sel;
  const double n = static_cast<double>(y.size());
  sel.rss_before = y.squaredNorm();
  double rss = sel.rss_before;
  if (y.size() < 4) return sel;
  // Columns scaled to unit norm so that the least squares is well conditioned.
  Eigen::VectorXd norm = X.colwise().norm().transpose();
  for (std::size_t step = 0; step < max_features; ++step) {
    double best_rss = rss, best_score = HUGE_VAL;
    int best = -1;
    Eigen::VectorXd best_coef;
    for (int j = 0; j < X.cols(); ++j) {
      if (!(norm[j] > 0.0)) continue;
      if (std::find(sel.columns.begin(), sel.columns.end(), static_cast<std::size_t>(j)) != sel.columns.end()) continue;
      Eigen::MatrixXd A(X.rows(), static_cast<Eigen::Index>(sel.columns.size() + 1));
      for (std::size_t c = 0; c < sel.columns.size(); ++c)
        A.col(static_cast<Eigen::Index>(c)) = X.col(static_cast<Eigen::Index>(sel.columns[c])) / norm[sel.columns[c]];
      A.col(A.cols() - 1) = X.col(j) / norm[j];
      const Eigen::VectorXd c = A.colPivHouseholderQr().solve(y);
      const double r = (y - A * c).squaredNorm();
      // Of columns that explain about the same, the simpler: each factor beyond the first (an angle function, a
      // sign, a phase restriction) must earn kComplexityCost ln(n) of log-likelihood, as a parameter does in BIC.
      // Many columns of the library are near-copies of each other on a plate driven along one axis; without this
      // the greedy choice among them is arbitrary and the bags disagree.
      const double score =
          n * std::log(std::max(r, 1e-300)) + kComplexityCost * complexity[static_cast<std::size_t>(j)] * std::log(n);
      if (score < best_score && r < rss * (1.0 - 1e-9)) {
        best_score = score;
        best_rss = r;
        best = j;
        best_coef = c;
      }
    }
    if (best < 0) break;
    const double delta_bic = n * std::log(std::max(best_rss, 1e-300) / std::max(rss, 1e-300)) + std::log(n);
    if (!(delta_bic < -min_delta_bic)) break;
    sel.columns.push_back(static_cast<std::size_t>(best));
    rss = best_rss;
    sel.coefficients = best_coef;
    for (std::size_t c = 0; c < sel.columns.size(); ++c)
      sel.coefficients[static_cast<Eigen::Index>(c)] /= norm[sel.columns[c]];
  }
  sel.rss_after = rss;
  return sel;
}

// The rows of the given trials (repeats allowed), with the existing parameters' columns projected out of the
// residual and of the library (Frisch-Waugh-Lovell): every selection is then a fit with those parameters re-fitted
// alongside, so a term is only what the model's own laws cannot express.
void Stack(const std::vector<TrialRows>& rows, const std::vector<std::size_t>& trials, std::size_t n_columns,
           std::size_t n_forced, Eigen::MatrixXd* X, Eigen::VectorXd* y) {
  std::size_t n = 0;
  for (std::size_t k : trials) n += rows[k].y.size();
  X->resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n_columns));
  y->resize(static_cast<Eigen::Index>(n));
  Eigen::MatrixXd F(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n_forced));
  Eigen::Index r = 0;
  for (std::size_t k : trials) {
    for (std::size_t i = 0; i < rows[k].y.size(); ++i, ++r) {
      (*y)[r] = rows[k].y[i];
      for (std::size_t j = 0; j < n_columns; ++j) (*X)(r, static_cast<Eigen::Index>(j)) = rows[k].column[j][i];
      for (std::size_t j = 0; j < n_forced; ++j) F(r, static_cast<Eigen::Index>(j)) = rows[k].forced[j][i];
    }
  }
  if (n_forced == 0 || n == 0) return;
  // Scaled to unit norm, the forced columns' basis from a rank-revealing QR.
  for (Eigen::Index j = 0; j < F.cols(); ++j) {
    const double norm = F.col(j).norm();
    if (norm > 0.0) F.col(j) /= norm;
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(F);
  qr.setThreshold(1e-8);
  const Eigen::Index rank = qr.rank();
  if (rank == 0) return;
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(F.rows(), rank);
  *y -= Q * (Q.transpose() * *y);
  *X -= Q * (Q.transpose() * *X);
}

}  // namespace

Discovery Discover(const Dataset& data, const Model& model, const std::vector<std::string>& existing,
                   const DiscoveryOptions& options, const std::string& prefix, int* simulations) {
  Discovery d;
  if (model.backend() != "rom") {
    d.why_not = "discovery needs a ROM model";
    return d;
  }
  const std::vector<LibraryColumn> library = FeatureLibrary();
  // The force residual in newtons, for the report: the plate's along its axis (recorded, or by inverse dynamics of
  // the pose), a hop's from its foot wrench or its IMU. The regression itself works in the recorded channels.
  const std::vector<double> force = model.IsRobot()
                                        ? FootForceResidual(data, model, &d.sigma_N, &d.force_source)
                                        : WeakForceResidual(data, model.plate(), &d.sigma_N, &d.force_source);
  double ss = 0.0;
  for (double f : force) ss += f * f;
  d.residual_rms_N = force.empty() ? 0.0 : std::sqrt(ss / static_cast<double>(force.size()));
  d.rows = force.size();
  const std::vector<TrialRows> rows = SensitivityRows(data, model, existing, library, simulations);
  std::vector<std::size_t> all(data.trials.size());
  for (std::size_t k = 0; k < all.size(); ++k) all[k] = k;
  Eigen::MatrixXd X;
  Eigen::VectorXd y;
  Stack(rows, all, library.size(), existing.size(), &X, &y);
  if (y.size() < 8) {
    d.why_not = "too few recorded samples (" + std::to_string(y.size()) + ")";
    return d;
  }
  d.residual_nrmse = std::sqrt(y.squaredNorm() / static_cast<double>(y.size()));
  std::vector<double> complexity;
  for (const LibraryColumn& c : library) {
    complexity.push_back(std::max<double>(0.0, static_cast<double>(c.features.size()) - 1.0) +
                         ((c.moving_in && c.moving_out) ? 0.0 : 1.0));
  }
  const Selection full = Forward(X, y, complexity, options.max_features, options.min_delta_bic);
  // Bagging over resamples of the trials: how often each column is selected.
  // Columns of one known effect (z and z_max while loading, a sign or an angle factor that is constant on a trial)
  // are near-copies: a bag that picks any of them picks that effect. Inclusion is counted per effect ("unnamed"
  // columns count alone), and per column for the report.
  auto group = [&](std::size_t c) {
    const LibraryColumn& col = library[c];
    const std::string name =
        NameOf(rom::ExtraTerm("g", col.direction, col.features, 1.0, col.moving_in, col.moving_out));
    return name == "unnamed" ? col.Label() : std::string(rom::DirectionName(col.direction)) + ":" + name;
  };
  std::map<std::size_t, int> count;
  std::map<std::string, int> group_count;
  std::mt19937 rng(options.seed);
  std::uniform_int_distribution<std::size_t> pick(0, data.trials.size() - 1);
  const int bags = data.trials.size() > 1 ? options.bags : 0;
  for (int b = 0; b < bags; ++b) {
    std::vector<std::size_t> sample;
    for (std::size_t i = 0; i < data.trials.size(); ++i) sample.push_back(pick(rng));
    Eigen::MatrixXd Xb;
    Eigen::VectorXd yb;
    Stack(rows, sample, library.size(), existing.size(), &Xb, &yb);
    std::set<std::string> groups;
    for (std::size_t c : Forward(Xb, yb, complexity, options.max_features, options.min_delta_bic).columns) {
      ++count[c];
      groups.insert(group(c));
    }
    for (const std::string& g : groups) ++group_count[g];
  }
  for (const auto& [c, n] : count) d.inclusion[library[c].Label()] = static_cast<double>(n) / bags;
  for (const auto& [g, n] : group_count) d.effect_inclusion[g] = static_cast<double>(n) / bags;
  // The candidate: the full fit's columns that the bags select often enough (all of them with one trial), less
  // those that carry a sliver of what the strongest carries (a near-copy of it, balancing its last digits).
  std::vector<double> contribution(full.columns.size());
  for (std::size_t i = 0; i < full.columns.size(); ++i)
    contribution[i] = std::abs(full.coefficients[static_cast<Eigen::Index>(i)]) *
                      X.col(static_cast<Eigen::Index>(full.columns[i])).norm();
  const double strongest_contribution =
      contribution.empty() ? 0.0 : *std::max_element(contribution.begin(), contribution.end());
  Eigen::VectorXd explained = Eigen::VectorXd::Zero(y.size());
  for (std::size_t i = 0; i < full.columns.size(); ++i) {
    const std::size_t c = full.columns[i];
    const double p = bags ? static_cast<double>(group_count[group(c)]) / bags : 1.0;
    if (p < options.inclusion || contribution[i] < kMinShare * strongest_contribution) continue;
    const LibraryColumn& col = library[c];
    const double coef = full.coefficients[static_cast<Eigen::Index>(i)];
    std::string name = prefix + "_" + std::to_string(d.terms.size() + 1);
    while (rom::FindExtraTerm(model.terrain(), name) >= 0) name += "_";
    d.terms.emplace_back(name, col.direction, col.features, coef, col.moving_in, col.moving_out);
    explained += coef * X.col(static_cast<Eigen::Index>(c));
  }
  if (d.terms.empty()) {
    d.why_not = full.columns.empty() ? "no feature of the library explains the residual (BIC)"
                                     : "no feature was selected in at least " +
                                           core::FormatShort(100.0 * options.inclusion) + " % of the bags";
    return d;
  }
  d.explained_nrmse = std::sqrt(explained.squaredNorm() / static_cast<double>(y.size()));
  // The strongest term names the candidate.
  std::size_t strongest = 0;
  double best = -1.0;
  for (std::size_t i = 0; i < d.terms.size(); ++i) {
    double contribution = 0.0;
    for (std::size_t j = 0; j < full.columns.size(); ++j) {
      const LibraryColumn& col = library[full.columns[j]];
      if (col.features == d.terms[i].features() && col.direction == d.terms[i].direction())
        contribution = std::abs(full.coefficients[static_cast<Eigen::Index>(j)]) *
                       X.col(static_cast<Eigen::Index>(full.columns[j])).norm();
    }
    if (contribution > best) {
      best = contribution;
      strongest = i;
    }
  }
  d.name = NameOf(d.terms[strongest]);
  for (const rom::ExtraTerm& t : d.terms) d.formula += (d.formula.empty() ? "" : " + ") + t.Formula();
  return d;
}

}  // namespace granular_hopper::diagnosis
