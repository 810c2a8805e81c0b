#include "granular_hopper/robot/hopper_frames.h"

#include <cmath>

namespace granular_hopper::robot {

LinkPose2 PoseInParent(const LinkPose2& X_WP, const LinkPose2& X_WC) {
  return {Rotate(-X_WP.angle_rad, X_WC.p_m - X_WP.p_m), X_WC.angle_rad - X_WP.angle_rad};
}

std::array<LinkPose2, kNumLegLinks> LegPosesInParents(const HopperKinematics& k) {
  std::array<LinkPose2, kNumLegLinks> out;
  for (int i = 0; i < kNumLegLinks; ++i) {
    const std::optional<LegLink> parent = LegLinkParent(static_cast<LegLink>(i));
    out[i] = PoseInParent(parent ? k.leg[static_cast<int>(*parent)] : k.body, k.leg[i]);
  }
  return out;
}

std::array<double, kNumLegLinks> JointPositions(const HopperModel& model, const HopperKinematics& k) {
  const std::array<LinkPose2, kNumLegLinks> rel = LegPosesInParents(k);
  std::array<double, kNumLegLinks> q;
  for (int i = 0; i < kNumLegLinks; ++i) {
    // remainder() gives [-pi, pi]; -pi is mapped to pi so the range is half-open as documented.
    double a = std::remainder(-model.joint_axis_sign[i] * rel[i].angle_rad, 2.0 * M_PI);
    if (a <= -M_PI) a += 2.0 * M_PI;
    q[i] = a;
  }
  return q;
}

}  // namespace granular_hopper::robot
