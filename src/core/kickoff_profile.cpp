#include "granular_hopper/core/kickoff_profile.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::core {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr std::size_t kMaxSamples = 1000000;

}  // namespace

void RequireKickoffAngle(double angle_rad) {
  RequireIn("kick-off angle", angle_rad, Interval::OpenClosed(0.0, kPi / 2), "rad");
}

double DegToRad(double deg) { return deg * kPi / 180.0; }
double RadToDeg(double rad) { return rad * 180.0 / kPi; }

KickoffProfile KickoffProfile::HalfSine(double f_max_N, double t_end_s, double angle_rad) {
  RequireIn("kick-off f_max", f_max_N, Interval::Closed(0.0, kMaxKickForceN), "N");
  RequireIn("kick-off t_end", t_end_s, Interval::OpenClosed(0.0, kMaxKickDurationS), "s");
  RequireKickoffAngle(angle_rad);
  KickoffProfile p;
  p.f_max_N_ = f_max_N;
  p.t_end_s_ = t_end_s;
  p.angle_rad_ = angle_rad;
  return p;
}

KickoffProfile KickoffProfile::Sampled(std::vector<double> times_s, std::vector<double> forces_N, double angle_rad) {
  RequireKickoffAngle(angle_rad);
  if (times_s.size() != forces_N.size()) {
    throw InvalidArgument("kick-off sampled profile: times has " + std::to_string(times_s.size()) +
                          " entries but forces has " + std::to_string(forces_N.size()) + "; they must match");
  }
  if (times_s.size() < 2 || times_s.size() > kMaxSamples) {
    throw InvalidArgument("kick-off sampled profile: " + std::to_string(times_s.size()) + " samples; expected [2, " +
                          std::to_string(kMaxSamples) + "]");
  }
  for (std::size_t i = 0; i < times_s.size(); ++i) {
    const std::string idx = "[" + std::to_string(i) + "]";
    RequireIn("kick-off times" + idx, times_s[i], Interval::Closed(0.0, kMaxKickDurationS), "s");
    RequireIn("kick-off forces" + idx, forces_N[i], Interval::Closed(0.0, kMaxKickForceN), "N");
    if (i > 0 && !(times_s[i] > times_s[i - 1])) {
      throw InvalidArgument("kick-off times" + idx + " = " + FormatNumber(times_s[i]) + " s is not after times[" +
                            std::to_string(i - 1) + "] = " + FormatNumber(times_s[i - 1]) +
                            " s: times must be strictly increasing");
    }
  }
  KickoffProfile p;
  p.angle_rad_ = angle_rad;
  p.f_max_N_ = *std::max_element(forces_N.begin(), forces_N.end());
  p.t_end_s_ = times_s.back();
  p.times_s_ = std::move(times_s);
  p.forces_N_ = std::move(forces_N);
  const auto peak = std::max_element(p.forces_N_.begin(), p.forces_N_.end());
  p.peak_time_s_ = p.times_s_[static_cast<std::size_t>(peak - p.forces_N_.begin())];
  return p;
}

double KickoffProfile::Force(double t_s) const {
  if (!IsSampled()) {
    if (t_s < 0.0 || t_s > t_end_s_) return 0.0;
    return f_max_N_ * std::sin(kPi * t_s / t_end_s_);
  }
  if (t_s < times_s_.front() || t_s > times_s_.back()) return 0.0;
  const auto hi = std::upper_bound(times_s_.begin(), times_s_.end(), t_s);
  if (hi == times_s_.end()) return forces_N_.back();
  const std::size_t i = static_cast<std::size_t>(hi - times_s_.begin());
  const double w = (t_s - times_s_[i - 1]) / (times_s_[i] - times_s_[i - 1]);
  return forces_N_[i - 1] + w * (forces_N_[i] - forces_N_[i - 1]);
}

double KickoffProfile::Force(double t_s, std::size_t* hint) const {
  if (!IsSampled() || t_s < times_s_.front() || t_s > times_s_.back()) return Force(t_s);
  std::size_t i = *hint < times_s_.size() && times_s_[*hint] <= t_s ? *hint : 0;
  while (i + 1 < times_s_.size() && times_s_[i + 1] <= t_s) ++i;
  *hint = i;
  if (i + 1 >= times_s_.size()) return forces_N_.back();
  const double w = (t_s - times_s_[i]) / (times_s_[i + 1] - times_s_[i]);
  return forces_N_[i] + w * (forces_N_[i + 1] - forces_N_[i]);
}

double KickoffProfile::DriveEnd() const { return IsSampled() ? times_s_.back() : t_end_s_; }

double KickoffProfile::PeakTime() const { return IsSampled() ? peak_time_s_ : 0.5 * t_end_s_; }

Eigen::Vector3d KickoffProfile::Axis_W() const {
  return Eigen::Vector3d(std::cos(angle_rad_), 0.0, -std::sin(angle_rad_));
}

bool KickoffProfile::operator==(const KickoffProfile& o) const {
  return f_max_N_ == o.f_max_N_ && t_end_s_ == o.t_end_s_ && angle_rad_ == o.angle_rad_ && times_s_ == o.times_s_ &&
         forces_N_ == o.forces_N_;
}

KickoffProfile PaperProfile(double angle_rad) { return KickoffProfile::HalfSine(500.0, 0.1, angle_rad); }

}  // namespace granular_hopper::core
