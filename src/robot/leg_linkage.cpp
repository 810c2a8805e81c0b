#include "granular_hopper/robot/leg_linkage.h"

#include <cmath>
#include <sstream>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/kickoff_profile.h"

namespace granular_hopper::robot {

using core::FormatShort;
using core::Interval;
using core::InvalidArgument;
using core::RequireIn;

namespace {

void RequireFinite(const std::string& name, const Vec2& p) {
  RequireIn(name + ".x", p.x(), Interval::Any(), "m");
  RequireIn(name + ".z", p.y(), Interval::Any(), "m");
}
}  // namespace

std::optional<Vec2> FourBar::Solve(const Vec2& p_tip, const Vec2& p_b) const {
  const Vec2 d = p_b - p_tip;
  const double dist = d.norm();
  if (!(dist > 0.0) || dist > coupler_m + rocker_m || dist < std::abs(coupler_m - rocker_m)) return std::nullopt;
  // Distance from the crank tip, along d, to the chord through both intersections; h is half the chord.
  const double a = (coupler_m * coupler_m - rocker_m * rocker_m + dist * dist) / (2.0 * dist);
  const double h = std::sqrt(std::max(0.0, coupler_m * coupler_m - a * a));
  const Vec2 u = d / dist;
  return Vec2(p_tip + a * u + branch * h * Perp(u));
}

int FourBar::BranchNearest(const Vec2& p_tip, const Vec2& p_b, double coupler_m, double rocker_m, const Vec2& near) {
  FourBar plus{coupler_m, rocker_m, 1}, minus{coupler_m, rocker_m, -1};
  const auto a = plus.Solve(p_tip, p_b), b = minus.Solve(p_tip, p_b);
  if (!a || !b) return 1;
  return (*a - near).norm() <= (*b - near).norm() ? 1 : -1;
}

void LegGeometry::Validate() const {
  RequireFinite("leg.hip_pivot", p_BA);
  RequireFinite("leg.upper_rocker_pivot", p_BD);
  RequireFinite("leg.upper_closure", p_KC);
  RequireFinite("leg.shin_pivot", p_KE);
  RequireFinite("leg.lower_rocker_pivot", p_KG0);
  RequireFinite("leg.lower_closure", p_FG);
  RequireIn("leg thigh length", thigh_m, Interval::Positive(), "m");
  RequireIn("leg upper rocker length", upper_rocker_m, Interval::Positive(), "m");
  RequireIn("leg shin length", shin_m, Interval::Positive(), "m");
  RequireIn("leg lower rocker length", lower_rocker_m, Interval::Positive(), "m");
  RequireIn("leg knee_ratio", knee_ratio, Interval::Any());
  RequireIn("leg upper closure distance |p_KC|", p_KC.norm(), Interval::Positive(), "m");
  RequireIn("leg lower closure distance |p_FG|", p_FG.norm(), Interval::Positive(), "m");
}

const char* LegLinkName(LegLink link) {
  switch (link) {
    case LegLink::kThigh:
      return "thigh";
    case LegLink::kUpperRocker:
      return "upper_rocker";
    case LegLink::kKnee:
      return "knee";
    case LegLink::kShin:
      return "shin";
    case LegLink::kLowerRocker:
      return "lower_rocker";
    case LegLink::kFoot:
      return "foot";
  }
  return "?";
}

LegLinkage::LegLinkage(LegGeometry geometry, double psi_ref_rad, double beta_ref_rad) : g_(std::move(geometry)) {
  g_.Validate();
  upper_ = FourBar{g_.p_KC.norm(), g_.upper_rocker_m, 1};
  lower_ = FourBar{g_.p_FG.norm(), g_.lower_rocker_m, 1};
  // Branches: the rocker tips where the bracket and the foot would be parallel to the body.
  const Vec2 p_Bk = g_.p_BA + g_.thigh_m * Dir(-M_PI / 2 + psi_ref_rad + beta_ref_rad);
  upper_.branch = FourBar::BranchNearest(p_Bk, g_.p_BD, upper_.coupler_m, upper_.rocker_m, p_Bk + g_.p_KC);
  const Vec2 p_KQ = g_.p_KE + g_.shin_m * Dir(-M_PI / 2 + psi_ref_rad + g_.knee_ratio * beta_ref_rad);
  lower_.branch = FourBar::BranchNearest(p_KQ, g_.p_KG0, lower_.coupler_m, lower_.rocker_m, p_KQ + g_.p_FG);
}

std::optional<LegPose> LegLinkage::SolveWhy(double psi, double beta, std::string* why) const {
  LegPose pose;
  const double a_thigh = -M_PI / 2 + psi + beta;
  const Vec2 p_Bk = g_.p_BA + g_.thigh_m * Dir(a_thigh);
  const auto p_C = upper_.Solve(p_Bk, g_.p_BD);
  if (!p_C) {
    if (why) {
      std::ostringstream s;
      s << "upper loop (body, thigh, knee, upper_rocker) cannot close: knee pivot to rocker pivot "
        << FormatShort((g_.p_BD - p_Bk).norm()) << " m, but closure " << FormatShort(upper_.coupler_m)
        << " m and upper rocker " << FormatShort(upper_.rocker_m) << " m";
      *why = s.str();
    }
    return std::nullopt;
  }
  const double a_knee = Angle(*p_C - p_Bk) - Angle(g_.p_KC);
  pose[static_cast<int>(LegLink::kThigh)] = {g_.p_BA, a_thigh};
  pose[static_cast<int>(LegLink::kUpperRocker)] = {g_.p_BD, Angle(*p_C - g_.p_BD)};
  pose[static_cast<int>(LegLink::kKnee)] = {p_Bk, a_knee};
  // Lower loop, solved in the bracket frame.
  const double a_shin_K = -M_PI / 2 + psi + g_.knee_ratio * beta;
  const Vec2 p_KQ = g_.p_KE + g_.shin_m * Dir(a_shin_K);
  const auto p_KG = lower_.Solve(p_KQ, g_.p_KG0);
  if (!p_KG) {
    if (why) {
      std::ostringstream s;
      s << "lower loop (knee, shin, foot, lower_rocker) cannot close: ankle to rocker pivot "
        << FormatShort((g_.p_KG0 - p_KQ).norm()) << " m, but closure " << FormatShort(lower_.coupler_m)
        << " m and lower rocker " << FormatShort(lower_.rocker_m) << " m";
      *why = s.str();
    }
    return std::nullopt;
  }
  const double a_foot_K = Angle(*p_KG - p_KQ) - Angle(g_.p_FG);
  auto to_body = [&](const Vec2& p_K) -> Vec2 { return p_Bk + Rotate(a_knee, p_K); };
  pose[static_cast<int>(LegLink::kShin)] = {to_body(g_.p_KE), a_knee + a_shin_K};
  pose[static_cast<int>(LegLink::kLowerRocker)] = {to_body(g_.p_KG0), a_knee + Angle(*p_KG - g_.p_KG0)};
  pose[static_cast<int>(LegLink::kFoot)] = {to_body(p_KQ), a_knee + a_foot_K};
  return pose;
}

std::optional<LegPose> LegLinkage::Solve(double psi_rad, double beta_rad) const {
  return SolveWhy(psi_rad, beta_rad, nullptr);
}

LegPose LegLinkage::SolveOrThrow(double psi_rad, double beta_rad) const {
  std::string why;
  auto pose = SolveWhy(psi_rad, beta_rad, &why);
  if (!pose) {
    throw InvalidArgument("leg linkage at leg axis " + FormatShort(core::RadToDeg(psi_rad)) + " deg, half-opening " +
                          FormatShort(core::RadToDeg(beta_rad)) + " deg: " + why);
  }
  return *pose;
}

void LegLinkage::CheckStroke(double psi_rad, double beta_lo_rad, double beta_hi_rad) const {
  RequireIn("leg stroke start (extended half-opening)", beta_lo_rad, Interval::Any(), "rad");
  RequireIn("leg stroke end (compressed half-opening)", beta_hi_rad, Interval::Closed(beta_lo_rad, M_PI), "rad");
  constexpr int kSamples = 200;
  double last_knee = 0.0, last_foot = 0.0;
  for (int i = 0; i <= kSamples; ++i) {
    const double beta = beta_lo_rad + (beta_hi_rad - beta_lo_rad) * i / kSamples;
    const LegPose pose = SolveOrThrow(psi_rad, beta);
    const double knee = pose[static_cast<int>(LegLink::kKnee)].angle_rad;
    const double foot = pose[static_cast<int>(LegLink::kFoot)].angle_rad;
    // A jump of the bracket or foot angle between neighbouring samples means a loop went through a collinear
    // (singular) position, where the real mechanism would lock or flip.
    constexpr double kMaxTurnPerSampleRad = 0.2;  // a smooth loop turns far less over 1/200 of the stroke
    if (i > 0 && (std::abs(std::remainder(knee - last_knee, 2 * M_PI)) > kMaxTurnPerSampleRad ||
                  std::abs(std::remainder(foot - last_foot, 2 * M_PI)) > kMaxTurnPerSampleRad)) {
      throw InvalidArgument("leg linkage passes a singular (collinear) position near half-opening " +
                            FormatShort(core::RadToDeg(beta)) + " deg at leg axis " +
                            FormatShort(core::RadToDeg(psi_rad)) +
                            " deg: a loop would lock or flip; change the pivots or the stroke");
    }
    last_knee = knee;
    last_foot = foot;
  }
}

}  // namespace granular_hopper::robot
