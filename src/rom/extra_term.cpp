#include "granular_hopper/rom/extra_term.h"

#include <algorithm>
#include <cmath>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::rom {

using core::InvalidArgument;

namespace {
constexpr std::size_t kMaxFeatures = 4;
constexpr std::size_t kMaxNameLength = 48;

double Sign(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }
}  // namespace

const std::vector<FeatureSpec>& FeatureTable() {
  static const std::vector<FeatureSpec> table{
      {Feature::kDepth, "depth", "z", "m", "depth of the body below the initial surface"},
      {Feature::kMaxDepth, "max_depth", "z_max", "m", "deepest point reached so far (the crater the bed keeps)"},
      {Feature::kVIn, "v_in", "v", "m/s", "velocity into the bed, dz/dt"},
      {Feature::kAbsVIn, "abs_v_in", "|v|", "m/s", "speed into or out of the bed"},
      {Feature::kSignVIn, "sign_v_in", "sgn(v)", "", "+1 moving in, -1 moving out, 0 at rest"},
      {Feature::kVSlip, "v_slip", "u", "m/s", "horizontal velocity along +x"},
      {Feature::kAbsVSlip, "abs_v_slip", "|u|", "m/s", "horizontal speed"},
      {Feature::kSignVSlip, "sign_v_slip", "sgn(u)", "", "direction of the horizontal motion"},
      {Feature::kSinAngle, "sin_angle", "sin(theta)", "", "sine of the intrusion angle from the horizontal"},
      {Feature::kCosAngle, "cos_angle", "cos(theta)", "", "cosine of the intrusion angle"},
      {Feature::kAccelIn, "accel_in", "a", "m/s^2", "acceleration into the bed (the term then acts as a mass)"},
  };
  return table;
}

const FeatureSpec& SpecOf(Feature f) {
  for (const FeatureSpec& s : FeatureTable()) {
    if (s.feature == f) return s;
  }
  throw InvalidArgument("feature " + std::to_string(static_cast<int>(f)) + " is not in the feature table");
}

Feature ParseFeature(const std::string& name) {
  std::string known;
  for (const FeatureSpec& s : FeatureTable()) {
    if (name == s.name) return s.feature;
    known += (known.empty() ? "" : ", ") + std::string(s.name);
  }
  throw InvalidArgument("feature '" + name + "' is not known: expected one of " + known);
}

double FeatureValue(Feature f, const ContactState& s) {
  switch (f) {
    case Feature::kDepth:
      return s.depth_m;
    case Feature::kMaxDepth:
      return s.max_depth_m;
    case Feature::kVIn:
      return s.v_in_mps;
    case Feature::kAbsVIn:
      return std::abs(s.v_in_mps);
    case Feature::kSignVIn:
      return Sign(s.v_in_mps);
    case Feature::kVSlip:
      return s.v_slip_mps;
    case Feature::kAbsVSlip:
      return std::abs(s.v_slip_mps);
    case Feature::kSignVSlip:
      return Sign(s.v_slip_mps);
    case Feature::kSinAngle:
      return s.sin_angle;
    case Feature::kCosAngle:
      return s.cos_angle;
    case Feature::kAccelIn:
      return 0.0;
  }
  return 0.0;
}

const char* DirectionName(TermDirection d) { return d == TermDirection::kNormal ? "normal" : "tangential"; }

TermDirection ParseDirection(const std::string& name) {
  if (name == "normal") return TermDirection::kNormal;
  if (name == "tangential") return TermDirection::kTangential;
  throw InvalidArgument("term direction '" + name + "' is not known: expected normal or tangential");
}

ExtraTerm::ExtraTerm(std::string name, TermDirection direction, std::vector<Feature> features, double coefficient,
                     bool acts_moving_in, bool acts_moving_out)
    : name_(std::move(name)),
      direction_(direction),
      features_(std::move(features)),
      coefficient_(coefficient),
      moving_in_(acts_moving_in),
      moving_out_(acts_moving_out) {
  const bool name_ok = !name_.empty() && name_.size() <= kMaxNameLength && name_[0] >= 'a' && name_[0] <= 'z' &&
                       std::all_of(name_.begin(), name_.end(),
                                   [](char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_'; });
  if (!name_ok) {
    throw InvalidArgument("extra term name '" + name_ + "' is not valid: expected [a-z][a-z0-9_]*, at most " +
                          std::to_string(kMaxNameLength) + " characters");
  }
  if (features_.size() > kMaxFeatures) {
    throw InvalidArgument("extra term '" + name_ + "' multiplies " + std::to_string(features_.size()) +
                          " features: expected at most " + std::to_string(kMaxFeatures));
  }
  if (std::count(features_.begin(), features_.end(), Feature::kAccelIn) > 1) {
    throw InvalidArgument("extra term '" + name_ + "' has accel_in more than once: expected it at most once (a term " +
                          "linear in the acceleration is a mass)");
  }
  core::RequireIn("extra term '" + name_ + "' coefficient", coefficient_, core::Interval::Any(), CoefficientUnit());
  if (!moving_in_ && !moving_out_) {
    throw InvalidArgument("extra term '" + name_ + "' acts in no phase: expected moving_in, moving_out or both");
  }
}

bool ExtraTerm::inertial() const {
  return std::find(features_.begin(), features_.end(), Feature::kAccelIn) != features_.end();
}

bool ExtraTerm::ActsAt(const ContactState& s) const { return s.v_in_mps > 0.0 ? moving_in_ : moving_out_; }

double ExtraTerm::Evaluate(const ContactState& s) const {
  if (!ActsAt(s)) return 0.0;
  double p = coefficient_;
  for (Feature f : features_) {
    if (f != Feature::kAccelIn) p *= FeatureValue(f, s);
  }
  return p;
}

ExtraTerm ExtraTerm::WithCoefficient(double coefficient) const {
  return ExtraTerm(name_, direction_, features_, coefficient, moving_in_, moving_out_);
}

std::string ExtraTerm::CoefficientUnit() const {
  std::string unit = "N";
  for (Feature f : features_) {
    const std::string u = SpecOf(f).unit;
    if (!u.empty()) unit += "/(" + u + ")";
  }
  return unit;
}

std::string ExtraTerm::Formula() const {
  // Tangential terms act along -x: the formula shows the force along +x, its sign folded into the number.
  const double shown = direction_ == TermDirection::kNormal ? coefficient_ : -coefficient_;
  std::string s = std::string(direction_ == TermDirection::kNormal ? "F_n = " : "F_t = ") + core::FormatShort(shown) +
                  " " + CoefficientUnit();
  for (Feature f : features_) s += " * " + std::string(SpecOf(f).symbol);
  if (!(moving_in_ && moving_out_)) s += moving_in_ ? " (moving in)" : " (moving out or at rest)";
  return s;
}

ExtraForces SumExtraTerms(const std::vector<ExtraTerm>& terms, const ContactState& s) {
  ExtraForces f;
  for (const ExtraTerm& t : terms) {
    const double v = t.Evaluate(s);
    const bool normal = t.direction() == TermDirection::kNormal;
    if (t.inertial()) {
      (normal ? f.normal_mass_kg : f.tangential_mass_kg) += v;
    } else if (normal) {
      f.normal_N += v;
    } else {
      f.tangential_N -= v;
    }
  }
  return f;
}

}  // namespace granular_hopper::rom
