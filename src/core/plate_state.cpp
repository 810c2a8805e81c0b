#include "granular_hopper/core/plate_state.h"

#include <cmath>

namespace granular_hopper::core {

const char* FaceName(PlateFace face) {
  switch (face) {
    case PlateFace::kBottom:
      return "bottom";
    case PlateFace::kTop:
      return "top";
    case PlateFace::kFront:
      return "front";
    case PlateFace::kBack:
      return "back";
    case PlateFace::kLeft:
      return "left";
    case PlateFace::kRight:
      return "right";
  }
  return "?";
}

double EffectiveFriction(double f_friction_N, double n_bottom_N) {
  if (!(n_bottom_N > kMinLoadForFrictionN)) return std::numeric_limits<double>::quiet_NaN();
  return f_friction_N / n_bottom_N;
}

double IntrusionAngle(const Eigen::Vector3d& v_W, double fallback_rad) {
  const double horizontal = std::hypot(v_W.x(), v_W.y());
  const double vertical = std::abs(v_W.z());
  // Below ~1 um/s the direction is numerical noise.
  if (horizontal + vertical < 1e-6) return fallback_rad;
  return std::atan2(vertical, horizontal);
}

}  // namespace granular_hopper::core
