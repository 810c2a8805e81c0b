#include "granular_hopper/rom/terrain_law.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/kickoff_profile.h"

namespace granular_hopper::rom {

using core::FormatNumber;
using core::Interval;
using core::InvalidArgument;
using core::RequireIn;

namespace {
constexpr double kHalfPi = 1.57079632679489661923;
constexpr double kMaxMu = 2.0;
constexpr double kMaxExponent = 10.0;
}  // namespace

DepthSpring::DepthSpring(double k) : k_(k) { RequireIn("DepthSpring stiffness", k, Interval::Positive(), "N/m"); }

PlasticUnloading::PlasticUnloading(double k_u) : k_u_(k_u) {
  RequireIn("PlasticUnloading unloading_stiffness", k_u, Interval::Positive(), "N/m");
}

double PlasticUnloading::Force(double depth_m, double max_depth_m, double peak_force_N) const {
  return std::max(0.0, peak_force_N - k_u_ * (max_depth_m - depth_m));
}

double PlasticUnloading::PermanentDepth(double max_depth_m, double peak_force_N) const {
  return std::max(0.0, max_depth_m - peak_force_N / k_u_);
}

ViscousDamper::ViscousDamper(double c) : c_(c) {
  RequireIn("ViscousDamper damping", c, Interval::NonNegative(), "N s/m");
}

InertialDrag::InertialDrag(double b0, double b1) : b0_(b0), b1_(b1) {
  RequireIn("InertialDrag drag", b0, Interval::NonNegative(), "N s^2/m^2");
  RequireIn("InertialDrag depth_gain", b1, Interval::NonNegative(), "N s^2/m^3");
}

AddedMass::AddedMass(double k) : k_(k) { RequireIn("AddedMass mass_per_depth", k, Interval::NonNegative(), "kg/m"); }

double InertialDrag::Force(double v_in_mps, double crater_depth_m) const {
  // Grains ahead of the plate are set in motion only while it moves in; moving out it leaves a cavity.
  if (v_in_mps <= 0.0) return 0.0;
  return (b0_ + b1_ * std::max(0.0, crater_depth_m)) * v_in_mps * v_in_mps;
}

FrictionTable::FrictionTable(std::vector<double> angles_rad, std::vector<double> mu)
    : angles_rad_(std::move(angles_rad)), mu_(std::move(mu)) {
  if (angles_rad_.empty() || angles_rad_.size() != mu_.size()) {
    throw InvalidArgument("FrictionTable: " + std::to_string(angles_rad_.size()) + " angles and " +
                          std::to_string(mu_.size()) + " friction values; expected the same number, at least one");
  }
  for (std::size_t i = 0; i < mu_.size(); ++i) {
    const std::string idx = "[" + std::to_string(i) + "]";
    RequireIn("FrictionTable angle" + idx, angles_rad_[i], Interval::Closed(0.0, kHalfPi), "rad");
    RequireIn("FrictionTable mu" + idx, mu_[i], Interval::Closed(0.0, kMaxMu));
    if (i > 0 && !(angles_rad_[i] > angles_rad_[i - 1])) {
      throw InvalidArgument("FrictionTable angle" + idx + " = " + FormatNumber(core::RadToDeg(angles_rad_[i])) +
                            " deg is not above angle[" + std::to_string(i - 1) +
                            "] = " + FormatNumber(core::RadToDeg(angles_rad_[i - 1])) +
                            " deg: the table must be sorted by strictly increasing angle");
    }
  }
}

double FrictionTable::Mu(double angle_rad) const {
  if (angle_rad <= angles_rad_.front()) return mu_.front();
  if (angle_rad >= angles_rad_.back()) return mu_.back();
  const auto hi = std::upper_bound(angles_rad_.begin(), angles_rad_.end(), angle_rad);
  const std::size_t i = static_cast<std::size_t>(hi - angles_rad_.begin());
  const double w = (angle_rad - angles_rad_[i - 1]) / (angles_rad_[i] - angles_rad_[i - 1]);
  return mu_[i - 1] + w * (mu_[i] - mu_[i - 1]);
}

CoulombFriction CoulombFriction::Fixed(double mu) {
  RequireIn("CoulombFriction mu", mu, Interval::Closed(0.0, kMaxMu));
  CoulombFriction f;
  f.mu_ = mu;
  return f;
}

CoulombFriction CoulombFriction::Table(FrictionTable table) {
  CoulombFriction f;
  f.table_ = std::move(table);
  return f;
}

CoulombFriction CoulombFriction::Power(double mu_max, double exponent) {
  RequireIn("CoulombFriction mu_max", mu_max, Interval::Closed(0.0, kMaxMu));
  RequireIn("CoulombFriction exponent", exponent, Interval::OpenClosed(0.0, kMaxExponent));
  CoulombFriction f;
  f.mu_ = mu_max;
  f.exponent_ = exponent;
  return f;
}

double CoulombFriction::Mu(double intrusion_angle_rad) const {
  if (table_) return table_->Mu(intrusion_angle_rad);
  if (exponent_ > 0.0) return mu_ * std::pow(std::max(0.0, std::cos(intrusion_angle_rad)), exponent_);
  return mu_;
}

std::string CoulombFriction::Describe() const {
  if (exponent_ > 0.0) return "friction mu(theta)=" + FormatNumber(mu_) + " cos(theta)^" + FormatNumber(exponent_);
  if (!table_) return "friction fixed mu=" + FormatNumber(mu_);
  std::string s = "friction table mu(theta)=";
  for (std::size_t i = 0; i < table_->mu().size(); ++i) {
    s += (i ? ", " : "") + FormatNumber(table_->mu()[i]) + "@" +
         FormatNumber(std::round(core::RadToDeg(table_->angles_rad()[i]) * 1e6) / 1e6) + "deg";
  }
  return s;
}

RomTerrain::RomTerrain(RomTerrainLaws laws) : laws_(std::move(laws)) {
  if (laws_.plasticity) {
    if (!laws_.spring) {
      throw InvalidArgument("RomTerrain: plasticity is enabled without the spring; it shapes the spring's unloading");
    }
    if (laws_.plasticity->unloading_stiffness_N_per_m() < laws_.spring->stiffness_N_per_m()) {
      throw InvalidArgument(
          "RomTerrain: unloading_stiffness = " + FormatNumber(laws_.plasticity->unloading_stiffness_N_per_m()) +
          " N/m is below the loading stiffness " + FormatNumber(laws_.spring->stiffness_N_per_m()) +
          " N/m; expected [" + FormatNumber(laws_.spring->stiffness_N_per_m()) + ", inf) N/m");
    }
  }
}

void RomTerrain::Reset() {
  max_depth_m_ = 0.0;
  peak_spring_N_ = 0.0;
}

double RomTerrain::SurfaceDepth() const {
  if (!laws_.plasticity) return 0.0;
  return laws_.plasticity->PermanentDepth(max_depth_m_, peak_spring_N_);
}

ContactState RomTerrain::StateAt(double depth_m, double v_in_mps, double v_slip_mps, double angle_rad) const {
  return StateAt(depth_m, v_in_mps, v_slip_mps, angle_rad, std::sin(angle_rad), std::cos(angle_rad));
}

ContactState RomTerrain::StateAt(double depth_m, double v_in_mps, double v_slip_mps, double angle_rad, double sin_angle,
                                 double cos_angle) const {
  ContactState s;
  s.sin_angle = sin_angle;
  s.cos_angle = cos_angle;
  s.depth_m = depth_m;
  s.max_depth_m = max_depth_m_;
  s.v_in_mps = v_in_mps;
  s.v_slip_mps = v_slip_mps;
  s.angle_rad = angle_rad;
  return s;
}

NormalForce RomTerrain::Normal(double z, double v_in) const { return Normal(StateAt(z, v_in, 0.0, kHalfPi)); }

NormalForce RomTerrain::Normal(const ContactState& s) const {
  const double z = s.depth_m, v_in = s.v_in_mps;
  NormalForce f;
  if (laws_.spring) {
    if (laws_.plasticity && z < max_depth_m_) {
      f.spring_N = laws_.plasticity->Force(z, max_depth_m_, peak_spring_N_);
    } else {
      f.spring_N = laws_.spring->Force(z);
    }
  }
  f.in_contact = z > SurfaceDepth();
  if (!f.in_contact) return f;
  if (laws_.damper) f.damper_N = laws_.damper->Force(v_in);
  if (laws_.inertial) f.inertial_N = laws_.inertial->Force(v_in, max_depth_m_);
  if (!laws_.extra.empty()) {
    f.extra = SumExtraTerms(laws_.extra, s);
    f.extra_N = f.extra.normal_N;
  }
  f.total_N = std::max(0.0, f.spring_N + f.damper_N + f.inertial_N + f.extra_N);
  return f;
}

void RomTerrain::Update(double z) {
  if (z > max_depth_m_) {
    max_depth_m_ = z;
    if (laws_.spring) peak_spring_N_ = laws_.spring->Force(z);
  }
}

double RomTerrain::Mu(double intrusion_angle_rad) const {
  return laws_.friction ? laws_.friction->Mu(intrusion_angle_rad) : 0.0;
}

double RomTerrain::CriticalTimeStep(double m) const {
  double k = 0.0;
  if (laws_.spring) k = laws_.spring->stiffness_N_per_m();
  if (laws_.plasticity) k = std::max(k, laws_.plasticity->unloading_stiffness_N_per_m());
  double c = laws_.damper ? laws_.damper->damping_Ns_per_m() : 0.0;
  // An extra normal term linear in depth is a spring, one linear in the speed a damper (dimensionless factors are at
  // most 1); terms of higher degree stiffen only with the state, as the inertial drag does.
  for (const ExtraTerm& t : laws_.extra) {
    if (t.direction() != TermDirection::kNormal || t.inertial()) continue;
    int depth = 0, speed = 0, other = 0;
    for (Feature f : t.features()) {
      if (f == Feature::kDepth) {
        ++depth;
      } else if (f == Feature::kVIn || f == Feature::kAbsVIn) {
        ++speed;
      } else if (*SpecOf(f).unit != '\0') {
        ++other;
      }
    }
    if (other == 0 && depth == 1 && speed == 0) k += std::abs(t.coefficient());
    if (other == 0 && depth == 0 && speed == 1) c += std::abs(t.coefficient());
  }
  if (k > 0.0) {
    // Semi-implicit Euler on m x'' + c x' + k x = 0 is stable for dt < (2/w)(sqrt(1 + zeta^2) - zeta).
    const double w = std::sqrt(k / m);
    const double zeta = c / (2.0 * std::sqrt(k * m));
    return 2.0 / w * (std::sqrt(1.0 + zeta * zeta) - zeta);
  }
  if (c > 0.0) return 2.0 * m / c;
  return std::numeric_limits<double>::infinity();
}

std::string RomTerrain::Describe() const {
  std::string s;
  auto add = [&s](const std::string& part) { s += (s.empty() ? "" : ", ") + part; };
  if (laws_.spring) add("spring k=" + FormatNumber(laws_.spring->stiffness_N_per_m()) + " N/m");
  if (laws_.plasticity) add("plasticity k_u=" + FormatNumber(laws_.plasticity->unloading_stiffness_N_per_m()) + " N/m");
  if (laws_.damper) add("damper c=" + FormatNumber(laws_.damper->damping_Ns_per_m()) + " N s/m");
  if (laws_.inertial) {
    add("inertial b0=" + FormatNumber(laws_.inertial->drag_Ns2_per_m2()) +
        " N s^2/m^2 b1=" + FormatNumber(laws_.inertial->depth_gain_Ns2_per_m3()) + " N s^2/m^3");
  }
  if (laws_.added_mass) add("added mass " + FormatNumber(laws_.added_mass->mass_per_depth_kg_per_m()) + " kg/m");
  if (laws_.friction) add(laws_.friction->Describe());
  for (const ExtraTerm& t : laws_.extra) add(t.name() + ": " + t.Formula());
  return s.empty() ? "no terrain terms (free fall)" : s;
}

}  // namespace granular_hopper::rom
