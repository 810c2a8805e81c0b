// The kick-off force profile: the paper's half sine F(t) = Fmax sin(pi t / t_end) (eq. 1) or a sampled shape.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace granular_hopper::core {

// What a real rig can push with: the paper drives a 0.585 kg plate with 500 N over 0.1 s, and no hopping rover's
// actuator or spring comes near 10 kN or kicks for 10 s. Beyond these a command is refused, not run into garbage.
constexpr double kMaxKickForceN = 1.0e4;
constexpr double kMaxKickDurationS = 10.0;
/// The steps a plate trial or a robot hop takes at most unless its config says otherwise (simulation.max_steps):
/// 10^8 steps are minutes of a ROM trial and hours of a DEM one, far beyond the paper's 0.15 s.
constexpr std::int64_t kDefaultMaxTrialSteps = 100000000;

/// Throws InvalidArgument unless angle_rad, a kick-off's axis from the horizontal, is in (0, pi/2].
void RequireKickoffAngle(double angle_rad);

/// A validated drive-force profile along a fixed axis. Construct with HalfSine() or Sampled(); both throw
/// InvalidArgument naming the bad field. Time t counts from the start of the trial.
class KickoffProfile {
 public:
  /// F(t) = f_max_N sin(pi t / t_end_s) on [0, t_end_s], zero elsewhere. angle_rad in (0, pi/2].
  static KickoffProfile HalfSine(double f_max_N, double t_end_s, double angle_rad);
  /// F(t) linear between (times_s[i], forces_N[i]), zero outside [times_s.front(), times_s.back()].
  static KickoffProfile Sampled(std::vector<double> times_s, std::vector<double> forces_N, double angle_rad);

  bool IsSampled() const { return !times_s_.empty(); }
  double f_max_N() const { return f_max_N_; }
  double t_end_s() const { return t_end_s_; }
  double angle_rad() const { return angle_rad_; }
  const std::vector<double>& times_s() const { return times_s_; }
  const std::vector<double>& forces_N() const { return forces_N_; }

  /// Drive force magnitude [N] at trial time t [s].
  double Force(double t_s) const;
  /// The same, for times that mostly move forward: *hint (start at 0) keeps the sample interval last used, so a
  /// trial's step-by-step lookups are O(1) instead of a search over the samples each step.
  double Force(double t_s, std::size_t* hint) const;
  /// Time after which the force stays zero [s].
  double DriveEnd() const;
  /// Time of the largest force [s] (the first one for a plateau); separates loading from unloading.
  double PeakTime() const;
  /// Unit vector of the force axis in the world frame (x forward, z up): (cos angle, 0, -sin angle).
  Eigen::Vector3d Axis_W() const;

  bool operator==(const KickoffProfile& other) const;

 private:
  KickoffProfile() = default;
  double f_max_N_ = 0.0;
  double t_end_s_ = 0.0;
  double angle_rad_ = 0.0;
  double peak_time_s_ = 0.0;  // cached: the phase tracker asks on every step
  std::vector<double> times_s_;
  std::vector<double> forces_N_;
};

/// The paper's profile (Table II): 500 N, 0.1 s, at the given angle.
KickoffProfile PaperProfile(double angle_rad);

double DegToRad(double deg);
double RadToDeg(double rad);

}  // namespace granular_hopper::core
