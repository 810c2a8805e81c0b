// Generic terrain terms: a coefficient times a product of contact-state features, acting along the bed's normal or
// along the surface. They carry physics the named laws have no switch for (a model-form correction the diagnosis
// discovered, or one a user writes by hand), and they are read, written, fitted and simulated like every other law.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace granular_hopper::rom {

/// What a term can see of the body in contact. Depth z is measured downwards from the initial surface; v_in = dz/dt;
/// v_slip is the horizontal velocity along +x (forward); angle is the intrusion angle from the horizontal.
struct ContactState {
  double depth_m = 0.0;
  double max_depth_m = 0.0;  // deepest point reached so far in this trial (the crater the bed remembers)
  double v_in_mps = 0.0;
  double v_slip_mps = 0.0;
  double angle_rad = 1.57079632679489661923;
  double sin_angle = 1.0, cos_angle = 0.0;  // of angle_rad (kept with it: a step evaluates them often)
};

/// The quantities a term may multiply. One table (FeatureTable) gives each its name, meaning and unit; parsing,
/// printing, evaluation and the diagnosis's regression library all go through it.
enum class Feature : std::uint8_t {
  kDepth,
  kMaxDepth,
  kVIn,
  kAbsVIn,
  kSignVIn,
  kVSlip,
  kAbsVSlip,
  kSignVSlip,
  kSinAngle,
  kCosAngle,
  kAccelIn,  // the body's acceleration into the bed: such a term acts through the body's inertia
};

struct FeatureSpec {
  Feature feature;
  const char* name;     // YAML spelling
  const char* symbol;   // in formulas
  const char* unit;     // SI; "" for dimensionless
  const char* meaning;  // one line
};

const std::vector<FeatureSpec>& FeatureTable();
const FeatureSpec& SpecOf(Feature f);
/// Throws core::InvalidArgument naming the text and listing every feature name.
Feature ParseFeature(const std::string& name);
/// The feature's value at a state (kAccelIn has none there: it is 0; inertial terms are evaluated without it).
double FeatureValue(Feature f, const ContactState& s);

enum class TermDirection : std::uint8_t { kNormal, kTangential };
const char* DirectionName(TermDirection d);
/// "normal" or "tangential"; throws InvalidArgument otherwise.
TermDirection ParseDirection(const std::string& name);

/// F = c * f_1 * ... * f_k while the body is in the bed and in one of the term's phases.
///   normal:      F acts upward on the body (positive c with a positive product resists intrusion);
///   tangential:  F acts along -x (positive c with a positive product resists forward slip), beside Coulomb friction.
/// A term with the feature accel_in is inertial: c times the other features is a mass that moves with the body
/// along the normal (as the added-mass law does), so it enters the body's inertia rather than its forces.
class ExtraTerm {
 public:
  /// name: [a-z][a-z0-9_]*, at most 48 characters; at most 4 features, accel_in at most once; coefficient finite;
  /// at least one phase. Throws core::InvalidArgument naming the bad value and what is expected.
  ExtraTerm(std::string name, TermDirection direction, std::vector<Feature> features, double coefficient,
            bool acts_moving_in = true, bool acts_moving_out = true);

  const std::string& name() const { return name_; }
  TermDirection direction() const { return direction_; }
  const std::vector<Feature>& features() const { return features_; }
  double coefficient() const { return coefficient_; }
  bool acts_moving_in() const { return moving_in_; }
  bool acts_moving_out() const { return moving_out_; }
  bool inertial() const;

  /// Whether the term acts at this state: moving in means v_in > 0, moving out v_in <= 0 (rest included).
  bool ActsAt(const ContactState& s) const;
  /// c times the product of its features other than accel_in, or 0 where it does not act: a force [N], or for an
  /// inertial term a mass [kg].
  double Evaluate(const ContactState& s) const;
  ExtraTerm WithCoefficient(double coefficient) const;

  /// "F_n = 120 * v_in * |v_in| (moving in)", with the coefficient's unit.
  std::string Formula() const;
  std::string CoefficientUnit() const;

 private:
  std::string name_;
  TermDirection direction_;
  std::vector<Feature> features_;
  double coefficient_;
  bool moving_in_, moving_out_;
};

/// Sums of the terms that act at a state: forces (normal upward, tangential along +x) and the inertial masses.
struct ExtraForces {
  double normal_N = 0.0;
  double tangential_N = 0.0;        // along +x: -c * product for each tangential term
  double normal_mass_kg = 0.0;      // inertial normal terms: their force is normal_mass * a_in, upward
  double tangential_mass_kg = 0.0;  // inertial tangential terms: their force is -tangential_mass * a_in along +x
};
ExtraForces SumExtraTerms(const std::vector<ExtraTerm>& terms, const ContactState& s);

}  // namespace granular_hopper::rom
