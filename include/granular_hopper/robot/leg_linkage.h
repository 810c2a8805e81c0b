// The hopper's leg: two four-bar loops (a Stephenson-type six-bar with a knee gear), solved in the sagittal plane.
//
// Planar convention of the robot core: points are (x, z) in a frame with x forward and z up; angles are
// counter-clockwise in that plane, from +x towards +z (a rotation of -angle about the frame's +y axis in 3D).
//
// Body frame B. The thigh turns about the hip pivot A on the body; the upper loop (body, thigh, knee bracket K,
// upper rocker pivoted at D on the body) carries the knee bracket. The shin turns about E on the bracket, geared
// to the thigh; the lower loop (bracket, shin, foot F, lower rocker pivoted at G0 on the bracket) carries the foot.
// With both loops parallelograms (the default hopper) the bracket and the foot stay parallel to the body, and with
// equal thigh and shin the foot travels on a straight line: the diamond (pantograph) mechanism the paper's
// half-sine force profile comes from, folded into two four-bar loops.
//
// The leg has one degree of freedom, the half-opening beta: thigh direction = -pi/2 + psi + beta, shin direction
// relative to the bracket = -pi/2 + psi + knee_ratio * beta. psi, the leg axis angle from straight down (negative:
// foot behind the hip, thrust forward), is set before the kick and held during it.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>

namespace granular_hopper::robot {

using Vec2 = Eigen::Vector2d;

inline Vec2 Dir(double angle_rad) { return Vec2(std::cos(angle_rad), std::sin(angle_rad)); }
inline double Angle(const Vec2& v) { return std::atan2(v.y(), v.x()); }
/// Rotation by +90 deg: J * v.
inline Vec2 Perp(const Vec2& v) { return Vec2(-v.y(), v.x()); }
inline Vec2 Rotate(double angle_rad, const Vec2& v) {
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  return Vec2(c * v.x() - s * v.y(), s * v.x() + c * v.y());
}

/// A four-bar loop: the crank turns about ground point a, the rocker about ground point b; the coupler is pinned
/// to the crank tip and to the rocker tip. Solve() finds the rocker tip by circle intersection.
struct FourBar {
  double coupler_m = 0.0;  // crank tip to the rocker's attachment on the coupler
  double rocker_m = 0.0;   // rocker pivot to the rocker tip
  int branch = 1;          // which of the two circle intersections (+1: left of crank tip -> rocker pivot)
  /// Rocker tip for a crank tip at p_tip and rocker pivot at p_b; nullopt when the loop cannot close there.
  std::optional<Vec2> Solve(const Vec2& p_tip, const Vec2& p_b) const;
  /// The branch that puts the rocker tip nearest `near` for this crank tip.
  static int BranchNearest(const Vec2& p_tip, const Vec2& p_b, double coupler_m, double rocker_m, const Vec2& near);
};

/// Geometry of the leg, every point in the frame of the link that carries it (see the file comment).
struct LegGeometry {
  Vec2 p_BA{0.0, -0.03};     // hip pivot on the body
  Vec2 p_BD{-0.025, -0.03};  // upper rocker pivot on the body
  double thigh_m = 0.06;     // A to the knee pivot Bk
  double upper_rocker_m = 0.06;
  Vec2 p_KC{-0.025, 0.0};  // upper rocker's attachment on the bracket (bracket origin: the knee pivot Bk)
  Vec2 p_KE{0.0, 0.0};     // shin pivot on the bracket
  Vec2 p_KG0{0.0, 0.025};  // lower rocker pivot on the bracket
  double shin_m = 0.06;    // E to the ankle Q (the foot frame's origin)
  double lower_rocker_m = 0.06;
  Vec2 p_FG{0.0, 0.025};     // lower rocker's attachment on the foot
  double knee_ratio = -1.0;  // shin turns by knee_ratio * beta (the knee gear)
  /// Throws InvalidArgument naming the field unless lengths are positive and finite and knee_ratio is finite.
  void Validate() const;
};

enum class LegLink { kThigh = 0, kUpperRocker, kKnee, kShin, kLowerRocker, kFoot };
constexpr int kNumLegLinks = 6;
const char* LegLinkName(LegLink link);

/// Pose of a link in the body frame: its origin and the direction of its x axis.
struct LinkPose2 {
  Vec2 p_m = Vec2::Zero();
  double angle_rad = 0.0;
};
using LegPose = std::array<LinkPose2, kNumLegLinks>;

/// Link frames: thigh and upper rocker at their pivots with x along the bar; knee bracket at the knee pivot,
/// shin at E and lower rocker at G0 with x along the bar; foot at the ankle Q. Bracket and foot angles are 0 when
/// parallel to the body.
class LegLinkage {
 public:
  /// Branches are chosen at (psi_ref, beta_ref) so that bracket and foot come out nearest parallel to the body.
  LegLinkage(LegGeometry geometry, double psi_ref_rad, double beta_ref_rad);
  /// Poses at leg axis psi and half-opening beta; nullopt where a loop cannot close.
  std::optional<LegPose> Solve(double psi_rad, double beta_rad) const;
  /// Like Solve, but throws InvalidArgument naming the loop, the angles and the lengths.
  LegPose SolveOrThrow(double psi_rad, double beta_rad) const;
  /// Throws unless both loops close on the whole of [beta_lo, beta_hi] (checked on a fine grid) and the loops keep
  /// their branch (no flip through a singular, collinear position).
  void CheckStroke(double psi_rad, double beta_lo_rad, double beta_hi_rad) const;
  const LegGeometry& geometry() const { return g_; }

 private:
  std::optional<LegPose> SolveWhy(double psi_rad, double beta_rad, std::string* why) const;
  LegGeometry g_;
  FourBar upper_;
  FourBar lower_;
};

}  // namespace granular_hopper::robot
