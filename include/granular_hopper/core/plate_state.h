// What a terrain backend reports about the driven plate after each step.
#pragma once

#include <Eigen/Core>
#include <array>
#include <limits>
#include <string>

namespace granular_hopper::core {

/// Faces named in the plate frame: front is +x, the direction the plate is pushed horizontally.
enum class PlateFace { kBottom = 0, kTop, kFront, kBack, kLeft, kRight };
constexpr int kNumPlateFaces = 6;
const char* FaceName(PlateFace face);

/// Force the bed exerts on one face, split along the face normal (bulldozing) and in its plane (friction) [N].
struct FaceForce {
  Eigen::Vector3d normal_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d tangential_W = Eigen::Vector3d::Zero();
};

/// Plate kinematics and contact forces. P is the plate body, Po the centre of its bottom face, W the world
/// frame (x forward, z up, bed surface at z = 0 before the trial). Forces are those that acted over the last step.
struct PlateState {
  double t_s = 0.0;                                     // time since the trial started
  double s_axis_m = 0.0;                                // displacement along the drive axis
  double v_axis_mps = 0.0;                              // velocity along the drive axis (+ into the bed)
  Eigen::Vector3d p_WPo_m = Eigen::Vector3d::Zero();    // position of Po in W
  Eigen::Vector3d v_WPo_mps = Eigen::Vector3d::Zero();  // velocity of Po in W
  double drive_force_N = 0.0;                           // drive force magnitude along the axis
  std::array<FaceForce, kNumPlateFaces> faces{};
  Eigen::Vector3d F_Po_W_N = Eigen::Vector3d::Zero();  // total bed force on the plate
  double n_bottom_N = 0.0;                             // normal force on the bottom face (>= 0)
  double f_friction_N = 0.0;                           // magnitude of the tangential force on the bottom face
  double added_mass_kg = std::numeric_limits<double>::quiet_NaN();

  const FaceForce& face(PlateFace f) const { return faces[static_cast<int>(f)]; }
  FaceForce& face(PlateFace f) { return faces[static_cast<int>(f)]; }
  double depth_m() const { return -p_WPo_m.z(); }
};

/// Below this bottom-face load the effective friction is undefined (reported as NaN) [N].
constexpr double kMinLoadForFrictionN = 1e-6;

/// Paper eq. 3: mu = F_friction / N_bottom; NaN while N_bottom <= kMinLoadForFrictionN.
double EffectiveFriction(double f_friction_N, double n_bottom_N);

/// Angle of the velocity v_W below (or above) the horizontal, in [0, pi/2]; fallback_rad when |v| is ~0.
double IntrusionAngle(const Eigen::Vector3d& v_W, double fallback_rad);

}  // namespace granular_hopper::core
