#include "granular_hopper/diagnosis/recording.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::diagnosis {

using core::FormatNumber;
using core::InvalidArgument;

namespace {

std::string Where(const std::string& source, const std::string& topic) { return "'" + source + "' " + topic; }

// The samples a stream recorded this long before t = 0 are its rest, from which its noise is estimated [s]: the plate
// waits on the bed for its drive, the robot stands for its release.
constexpr double kRestS = 0.1;

// Stamps for people: 13 significant digits keep microseconds of an epoch time without float noise.
std::string Stamp(double t_s) { return core::FormatShort(t_s, 13); }

}  // namespace

void ValidateStream(const Stream& s, const std::string& source, std::size_t min_samples, const StreamLimits& limits) {
  if (s.v.size() != s.t_s.size()) {
    throw InvalidArgument(Where(source, s.topic) + ": " + std::to_string(s.t_s.size()) + " stamps but " +
                          std::to_string(s.v.size()) + " values");
  }
  if (s.size() < min_samples) {
    throw InvalidArgument(Where(source, s.topic) + " has " + std::to_string(s.size()) + " samples; at least " +
                          std::to_string(min_samples) + " are needed");
  }
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!std::isfinite(s.t_s[i])) {
      throw InvalidArgument(Where(source, s.topic) + ": stamp of sample " + std::to_string(i) + " is not finite");
    }
    if (!s.v[i].allFinite()) {
      throw InvalidArgument(Where(source, s.topic) + " at t = " + Stamp(s.t_s[i]) + " s: value (" +
                            FormatNumber(s.v[i].x()) + ", " + FormatNumber(s.v[i].y()) + ", " +
                            FormatNumber(s.v[i].z()) + ") is not finite");
    }
    for (int c = 0; c < 3; ++c) {
      if (std::abs(s.v[i][c]) > limits.max_abs[c]) {
        throw InvalidArgument(Where(source, s.topic) + " at t = " + Stamp(s.t_s[i]) + " s: " + limits.name[c] + " = " +
                              FormatNumber(s.v[i][c]) + " " + limits.unit[c] +
                              " is beyond what a rig records (expected |" + limits.name[c] +
                              "| <= " + FormatNumber(limits.max_abs[c]) + " " + limits.unit[c] + ")");
      }
    }
    if (i > 0 && s.t_s[i] < s.t_s[i - 1]) {
      throw InvalidArgument(Where(source, s.topic) + " at t = " + Stamp(s.t_s[i]) +
                            " s: the stamp goes backwards (previous " + Stamp(s.t_s[i - 1]) + " s)");
    }
  }
}

double DriveOnset(const Stream& command, const std::string& source, double threshold_fraction) {
  double peak = 0.0;
  for (const auto& f : command.v) peak = std::max(peak, f.norm());
  if (!(peak > 0.0)) throw InvalidArgument(Where(source, command.topic) + ": the drive force is zero throughout");
  const double threshold = threshold_fraction * peak;
  for (std::size_t i = 0; i < command.size(); ++i) {
    if (command.v[i].norm() > threshold) {
      if (i == 0) {
        throw InvalidArgument(Where(source, command.topic) + " at t = " + Stamp(command.t_s[0]) +
                              " s: the drive is already on at the first sample; the recording must start before "
                              "the drive's onset");
      }
      return command.t_s[i - 1];
    }
  }
  return command.t_s.front();  // not reached: the peak sample exceeds the threshold
}

std::vector<Eigen::Vector3d> Resample(const Stream& s, const std::vector<double>& grid_s, const std::string& source) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(grid_s.size());
  std::size_t k = 0;
  // A grid computed as t0 + i dt may overshoot a stream that ends on its last point by rounding.
  const double tolerance = 1e-9 * std::max(1.0, std::abs(s.t_s.back()));
  for (double t0 : grid_s) {
    const double t = t0 > s.t_s.back() && t0 - s.t_s.back() <= tolerance ? s.t_s.back() : t0;
    if (t < s.t_s.front() || t > s.t_s.back()) {
      throw InvalidArgument(Where(source, s.topic) + ": t = " + Stamp(t) + " s is outside the recorded span [" +
                            Stamp(s.t_s.front()) + ", " + Stamp(s.t_s.back()) + "] s");
    }
    // Of samples at one stamp the last is the newest (the simulator publishes the standing robot and the released one
    // at the release's stamp): k is the last sample at or before t.
    while (k + 1 < s.size() && s.t_s[k + 1] <= t) ++k;
    if (k + 1 >= s.size() || s.t_s[k] == t) {
      out.push_back(s.v[k]);
      continue;
    }
    // t lies in (t_k, t_k+1) here.
    const double a = (t - s.t_s[k]) / (s.t_s[k + 1] - s.t_s[k]);
    out.push_back((1.0 - a) * s.v[k] + a * s.v[k + 1]);
  }
  return out;
}

namespace {

// A stamp within this of its slot's time is on the grid [s] (rounding of t0 + i dt).
constexpr double kOnGridS = 1e-9;

}  // namespace

double MedianSpacing(const std::vector<double>& t) {
  std::vector<double> d;
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (t[i] > t[i - 1]) d.push_back(t[i] - t[i - 1]);
  }
  if (d.empty()) return 0.0;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

double EstimateNoise(const std::vector<std::vector<double>>& runs) {
  std::vector<double> d;
  for (const std::vector<double>& x : runs) {
    for (std::size_t i = 3; i < x.size(); ++i) d.push_back(std::abs(x[i] - 3.0 * x[i - 1] + 3.0 * x[i - 2] - x[i - 3]));
  }
  if (d.size() < 5) return 0.0;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  // White noise of sigma: the third difference has sigma sqrt(20), and the median of |N(0, s)| is 0.6745 s.
  return d[d.size() / 2] / (0.6745 * std::sqrt(20.0));
}

double EstimateNoise(const std::vector<double>& x) { return EstimateNoise(std::vector<std::vector<double>>{x}); }

StreamView ViewStream(const Stream& s, const std::vector<double>& grid_s, double t0_s, double rest_s) {
  StreamView out;
  out.topic = s.topic;
  const std::size_t n = grid_s.size();
  out.v.assign(n, Eigen::Vector3d::Zero());
  out.offset_s.assign(n, 0.0);
  out.present.assign(n, 0);
  out.spacing_s = MedianSpacing(s.t_s);
  if (n == 0) return out;
  const double dt = n > 1 ? grid_s[1] - grid_s[0] : (out.spacing_s > 0.0 ? out.spacing_s : 1e-3);
  const double gap = kGapSpacings * out.spacing_s;
  double last_in_span = grid_s.front();  // for the gaps: the previous sample within the span (or the span's start)
  for (std::size_t j = 0; j < s.size(); ++j) {
    const double t = s.t_s[j];
    if (t < t0_s && t >= t0_s - rest_s) {
      // At rest before t = 0: runs of consecutive samples, split at gaps.
      if (out.rest.empty() || (j > 0 && s.t_s[j] - s.t_s[j - 1] > gap)) out.rest.emplace_back();
      out.rest.back().push_back(s.v[j]);
    }
    if (t < grid_s.front() - 0.5 * dt || t > grid_s.back() + 0.5 * dt) continue;
    const auto slot = static_cast<std::size_t>(
        std::clamp<long long>(std::llround((t - grid_s.front()) / dt), 0, static_cast<long long>(n) - 1));
    double off = t - grid_s[slot];
    if (std::abs(off) > 0.5 * dt + kOnGridS) continue;
    if (std::abs(off) < kOnGridS) off = 0.0;
    ++out.recorded;
    // A gap: further from the previous sample in the span (or from the span's start) than the gap spacing.
    if (t - last_in_span > gap && out.spacing_s > 0.0) out.gaps.push_back({last_in_span - t0_s, t - t0_s});
    last_in_span = t;
    // Of two samples for one slot the nearer is kept; of samples at one stamp the last (the newest).
    if (out.present[slot] && std::abs(off) > std::abs(out.offset_s[slot])) {
      ++out.unslotted;
      continue;
    }
    if (out.present[slot]) ++out.unslotted;
    out.v[slot] = s.v[j];
    out.offset_s[slot] = off;
    out.present[slot] = 1;
  }
  if (grid_s.back() - last_in_span > gap && out.spacing_s > 0.0)
    out.gaps.push_back({last_in_span - t0_s, grid_s.back() - t0_s});
  return out;
}

std::size_t DropOutliers(Stream& s) {
  const std::size_t n = s.size();
  if (n < 7) return 0;
  std::vector<bool> bad(n, false);
  for (int c = 0; c < 3; ++c) {
    std::vector<double> x(n);
    for (std::size_t i = 0; i < n; ++i) x[i] = s.v[i][c];
    const double sigma = EstimateNoise(x);
    std::vector<double> sorted = x;
    std::sort(sorted.begin(), sorted.end());
    const double spread = sorted[static_cast<std::size_t>(0.99 * static_cast<double>(n - 1))] -
                          sorted[static_cast<std::size_t>(0.01 * static_cast<double>(n - 1))];
    const double base = std::max(20.0 * sigma, 0.05 * spread);
    if (!(base > 0.0)) continue;
    for (std::size_t i = 1; i + 1 < n; ++i) {
      double pred[3];
      int m = 0;
      for (std::size_t k = 1; k <= 3 && k <= i && i + k < n; ++k) {
        const double ta = s.t_s[i - k], tb = s.t_s[i + k];
        const double a = tb > ta ? (s.t_s[i] - ta) / (tb - ta) : 0.5;
        pred[m++] = (1.0 - a) * x[i - k] + a * x[i + k];
      }
      std::sort(pred, pred + m);
      // Their disagreement as the median distance from their median: a neighbour that is itself a marker swap (two
      // in a row) spoils one line, not the test.
      const double mid = pred[m / 2];
      double dev[3];
      for (int j = 0; j < m; ++j) dev[j] = std::abs(pred[j] - mid);
      std::sort(dev, dev + m);
      const double disagreement = 2.0 * dev[m / 2];
      if (std::abs(x[i] - mid) > base + 3.0 * disagreement) bad[i] = true;
    }
  }
  std::size_t dropped = 0, w = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (bad[i]) {
      ++dropped;
      continue;
    }
    s.t_s[w] = s.t_s[i];
    s.v[w] = s.v[i];
    ++w;
  }
  s.t_s.resize(w);
  s.v.resize(w);
  return dropped;
}

AlignedTrial Align(const PlateRecording& r, double dt_s, std::size_t min_samples) {
  core::RequireIn("alignment grid step", dt_s, core::Interval::Positive(), "s");
  ValidateStream(r.command_N, r.source, min_samples, kForceLimits);
  ValidateStream(r.position_m, r.source, min_samples, kPositionLimits);
  if (r.terrain_N) ValidateStream(*r.terrain_N, r.source, min_samples, kForceLimits);
  Stream position = r.position_m;
  const std::size_t outliers = DropOutliers(position);
  AlignedTrial a;
  a.source = r.source;
  a.clock_offset_s = DriveOnset(r.command_N, r.source);
  double end = std::min(r.command_N.t_s.back(), position.t_s.back());
  if (r.terrain_N) end = std::min(end, r.terrain_N->t_s.back());
  const double start =
      std::max({a.clock_offset_s, position.t_s.front(), r.terrain_N ? r.terrain_N->t_s.front() : a.clock_offset_s});
  if (start > a.clock_offset_s) {
    throw InvalidArgument("'" + r.source + "': the pose (or terrain force) starts at " + Stamp(start) +
                          " s, after the drive's onset at " + Stamp(a.clock_offset_s) + " s");
  }
  if (!(end > a.clock_offset_s)) {
    throw InvalidArgument("'" + r.source + "': a stream ends at " + Stamp(end) + " s, not after the drive's onset at " +
                          Stamp(a.clock_offset_s) + " s");
  }
  const auto n = static_cast<std::size_t>(std::floor((end - a.clock_offset_s) / dt_s + 1e-9)) + 1;
  if (n < min_samples) {
    throw InvalidArgument("'" + r.source + "': only " + FormatNumber(end - a.clock_offset_s) +
                          " s recorded after the drive's onset, " + std::to_string(n) + " samples at dt " +
                          FormatNumber(dt_s) + " s; at least " + std::to_string(min_samples) + " are needed");
  }
  std::vector<double> grid(n);
  for (std::size_t i = 0; i < n; ++i) grid[i] = a.clock_offset_s + static_cast<double>(i) * dt_s;
  a.command_N = Resample(r.command_N, grid, r.source);
  a.position_m = Resample(position, grid, r.source);
  a.position_view = ViewStream(position, grid, a.clock_offset_s, kRestS);
  a.position_view->outliers = outliers;
  if (r.terrain_N) {
    a.terrain_N = Resample(*r.terrain_N, grid, r.source);
    a.terrain_view = ViewStream(*r.terrain_N, grid, a.clock_offset_s, kRestS);
  }
  a.t_s.resize(n);
  for (std::size_t i = 0; i < n; ++i) a.t_s[i] = static_cast<double>(i) * dt_s;
  return a;
}

}  // namespace granular_hopper::diagnosis

namespace granular_hopper::diagnosis {

namespace {

// Planar angles read from quaternions wrap at +-pi; a body that turns past it in flight must not jump by 2 pi.
// Component k of each value is the angle.
void UnwrapAngle(Stream& s, int k = 2) {
  for (std::size_t i = 1; i < s.size(); ++i) {
    double d = s.v[i][k] - s.v[i - 1][k];
    while (d > M_PI) d -= 2.0 * M_PI, s.v[i][k] -= 2.0 * M_PI;
    while (d < -M_PI) d += 2.0 * M_PI, s.v[i][k] += 2.0 * M_PI;
  }
}

// A hop's take-off: the height's slope is taken over this much either side [s].
constexpr double kTakeoffSmoothS = 0.003;

// The robot stands still before its release; its standing x is averaged over this long [s].
constexpr double kStandingS = 0.1;

double StandingX(const Stream& s, double t0) {
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < s.size() && s.t_s[i] <= t0; ++i) {
    if (s.t_s[i] >= t0 - kStandingS) sum += s.v[i].x(), ++n;
  }
  return n > 0 ? sum / n : s.v.front().x();
}

// A hop whose apex is this much above its release counts as a flight, and its touch-down ends the grid [m].
constexpr double kMinFlightHeightM = 0.005;

// Stamp at which the hop released at t0 touches down again: after the apex (of the body's height), the first sample
// at which the sole centre is back on the surface (z <= 0), or, with the body's pose alone, the body back at its
// height at release (what a simulator's bag also shows once it stands the robot up again). Infinity for no flight.
double Touchdown(const Stream& body, const Stream* foot, double t0, double end) {
  std::size_t apex = 0;
  double z0 = 0.0, z_apex = -HUGE_VAL;
  bool have_z0 = false;
  for (std::size_t i = 0; i < body.size(); ++i) {
    if (body.t_s[i] < t0 || body.t_s[i] > end) continue;
    if (!have_z0) z0 = body.v[i].y(), have_z0 = true;
    if (body.v[i].y() > z_apex) z_apex = body.v[i].y(), apex = i;
  }
  if (!have_z0 || !(z_apex > z0 + kMinFlightHeightM)) return HUGE_VAL;
  const double t_apex = body.t_s[apex];
  const Stream& s = foot ? *foot : body;
  const double ground = foot ? 0.0 : z0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.t_s[i] > t_apex && s.t_s[i] <= end && s.v[i].y() <= ground) return s.t_s[i];
  }
  return HUGE_VAL;
}

// The view of the first `keep` slots, the last at t_last_s on the grid's clock.
void Truncate(StreamView& v, std::size_t keep, double t_last_s) {
  if (keep >= v.slots()) return;
  for (std::size_t i = keep; i < v.slots(); ++i) v.recorded -= v.present[i];
  v.v.resize(keep);
  v.offset_s.resize(keep);
  v.present.resize(keep);
  std::vector<std::pair<double, double>> gaps;
  for (auto [a, b] : v.gaps) {
    if (a < t_last_s) gaps.push_back({a, std::min(b, t_last_s)});
  }
  v.gaps = std::move(gaps);
}

}  // namespace

std::size_t TakeoffIndex(const std::vector<double>& t_s, const std::vector<Eigen::Vector3d>& body) {
  const std::size_t n = t_s.size();
  if (n < 3) return 0;
  const double dt = t_s[1] - t_s[0];
  const auto half = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(kTakeoffSmoothS / dt)));
  std::size_t apex = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (body[i].y() > body[apex].y()) apex = i;
  }
  std::size_t takeoff = 0;
  double v_best = -HUGE_VAL;
  for (std::size_t i = half; i + half < n && i <= apex; ++i) {
    const double v = (body[i + half].y() - body[i - half].y()) / (2.0 * static_cast<double>(half) * dt);
    if (v > v_best) v_best = v, takeoff = i;
  }
  return takeoff;
}

Stream DeadReckonBody(const Stream& imu, double t0_s, const std::string& source, double standing_s, double t_end_s) {
  std::size_t i0 = 0;
  while (i0 + 1 < imu.size() && imu.t_s[i0 + 1] <= t0_s) ++i0;
  if (imu.size() == 0 || imu.t_s[i0] > t0_s) {
    throw InvalidArgument(Where(source, imu.topic) + " has no sample at or before the release at " + Stamp(t0_s) +
                          " s: without a body pose, the IMU must record the robot standing before it (its gravity "
                          "gives the start pitch)");
  }
  Eigen::Vector2d f_stand = Eigen::Vector2d::Zero();
  int n = 0;
  for (std::size_t i = i0 + 1; i-- > 0 && imu.t_s[i] >= t0_s - standing_s;) f_stand += imu.v[i].head<2>(), ++n;
  if (n == 0) f_stand = imu.v[i0].head<2>(), n = 1;
  f_stand /= n;
  const double g = f_stand.norm();
  if (!(g > 0.0))
    throw InvalidArgument(Where(source, imu.topic) + ": no specific force while standing before " + Stamp(t0_s) +
                          " s (expected gravity, > 0 m/s^2)");
  // Standing, the IMU reads gravity turned into the body: f_B = (g sin(pitch), g cos(pitch)).
  double pitch = std::atan2(f_stand.x(), f_stand.y());
  Eigen::Vector2d p_W = Eigen::Vector2d::Zero(), v_W = Eigen::Vector2d::Zero();
  Stream path{imu.topic + " (dead-reckoned)", {imu.t_s[i0]}, {Eigen::Vector3d(0.0, 0.0, pitch)}};
  // One hop's path: a recording of several hops is integrated per hop, from each one's standing start.
  for (std::size_t i = i0 + 1; i < imu.size() && imu.t_s[i - 1] < t_end_s; ++i) {
    const double dt = imu.t_s[i] - imu.t_s[i - 1];
    // Each sample is the mean over the interval before it (as an IMU's filter, and robot::ImuBetween, give it).
    pitch += 0.5 * (imu.v[i - 1].z() + imu.v[i].z()) * dt;
    const double c = std::cos(pitch), s = std::sin(pitch);
    const Eigen::Vector2d f_W(c * imu.v[i].x() - s * imu.v[i].y(), s * imu.v[i].x() + c * imu.v[i].y());
    v_W += (f_W - Eigen::Vector2d(0.0, g)) * dt;
    p_W += v_W * dt;
    path.t_s.push_back(imu.t_s[i]);
    path.v.emplace_back(p_W.x(), p_W.y(), pitch);
  }
  return path;
}

std::vector<AlignedTrial> AlignHops(const HopRecording& r, double dt_s, std::size_t min_samples, double max_flight_s,
                                    const std::string& leg_joint) {
  core::RequireIn("alignment grid step", dt_s, core::Interval::Positive(), "s");
  core::RequireIn("flight kept after take-off", max_flight_s,
                  core::Interval{0.0, std::numeric_limits<double>::infinity(), true, false}, "s");
  if (r.kickoffs.empty())
    throw InvalidArgument("'" + r.source + "' has no /kickoff: a hop is aligned on its release, which it records");
  if (!r.body_pose && !r.imu) {
    throw InvalidArgument("'" + r.source +
                          "' records neither /hopper/body_pose nor /hopper/imu: a hop's motion needs the body's pose "
                          "or an IMU on the body");
  }
  std::optional<Stream> body = r.body_pose;
  std::size_t body_outliers = 0, foot_outliers = 0;
  if (body) {
    ValidateStream(*body, r.source, min_samples, kPlanarPoseLimits);
    UnwrapAngle(*body);
    body_outliers = DropOutliers(*body);
  }
  std::optional<Stream> foot = r.foot_pose, wrench = r.foot_wrench, imu = r.imu;
  if (foot) {
    ValidateStream(*foot, r.source, min_samples, kPlanarPoseLimits);
    UnwrapAngle(*foot);
    foot_outliers = DropOutliers(*foot);
  }
  if (wrench) ValidateStream(*wrench, r.source, min_samples, kPlanarWrenchLimits);
  if (imu) ValidateStream(*imu, r.source, min_samples, kPlanarImuLimits);
  std::optional<Stream> joint;
  if (!r.joints.empty()) {
    const auto it = r.joints.find(leg_joint);
    if (it == r.joints.end()) {
      std::string names;
      for (const auto& [name, s] : r.joints) names += (names.empty() ? "" : ", ") + name;
      throw InvalidArgument("'" + r.source + "' /joint_states has no joint '" + leg_joint +
                            "' (the model's first leg joint); it has " + names);
    }
    joint = it->second;
    ValidateStream(*joint, r.source, min_samples, kJointLimits);
    UnwrapAngle(*joint, 0);
  }
  ValidateStream(r.leg_command_N, r.source, 0, kLegCommandLimits);
  for (std::size_t k = 1; k < r.kickoffs.size(); ++k) {
    if (!(r.kickoffs[k].t_s > r.kickoffs[k - 1].t_s))
      throw InvalidArgument("'" + r.source + "' /kickoff at t = " + Stamp(r.kickoffs[k].t_s) +
                            " s: not after the kick-off before it (" + Stamp(r.kickoffs[k - 1].t_s) + " s)");
  }
  std::vector<AlignedTrial> out;
  for (std::size_t k = 0; k < r.kickoffs.size(); ++k) {
    const HopKickoff& kick = r.kickoffs[k];
    const double t0 = kick.t_s;
    if (!std::isfinite(t0))
      throw InvalidArgument("'" + r.source + "' /kickoff " + std::to_string(k) + ": time not finite");
    core::RequireIn("'" + r.source + "' /kickoff at t = " + Stamp(t0) + " s: angle", kick.angle_rad,
                    core::Interval::OpenClosed(0.0, M_PI / 2), "rad");
    AlignedTrial a;
    a.source = r.kickoffs.size() > 1 ? r.source + "#" + std::to_string(k + 1) : r.source;
    a.clock_offset_s = t0;
    double end = HUGE_VAL;
    std::string ends;  // the stream that ends first, for the message
    if (k + 1 < r.kickoffs.size()) end = r.kickoffs[k + 1].t_s - 0.5 * dt_s, ends = "the next /kickoff";
    for (const std::optional<Stream>* s : {&body, &foot, &wrench, &imu, &joint}) {
      if (!*s) continue;
      if ((*s)->t_s.front() > t0)
        throw InvalidArgument(Where(r.source, (*s)->topic) + " starts at " + Stamp((*s)->t_s.front()) +
                              " s, after the release at " + Stamp(t0) + " s");
      if ((*s)->t_s.back() < end) end = (*s)->t_s.back(), ends = (*s)->topic;
    }
    // Without a body pose, the body's path from the IMU: it places the take-off and the touch-down.
    std::optional<Stream> reckoned;
    if (!body) reckoned = DeadReckonBody(*imu, t0, r.source, kStandingS, end);
    const Stream& path = body ? *body : *reckoned;
    const double last = end;
    end = std::min(end, Touchdown(path, foot ? &*foot : nullptr, t0, end));
    if (!(end > t0))
      throw InvalidArgument("'" + a.source + "': nothing recorded after the release at " + Stamp(t0) + " s (" + ends +
                            " ends at " + Stamp(last) + " s)");
    const auto n = static_cast<std::size_t>(std::floor((end - t0) / dt_s + 1e-9)) + 1;
    if (n < min_samples) {
      throw InvalidArgument("'" + a.source + "': only " + FormatNumber(end - t0) + " s recorded after the release, " +
                            std::to_string(n) + " samples at dt " + FormatNumber(dt_s) + " s; at least " +
                            std::to_string(min_samples) + " are needed");
    }
    std::vector<double> grid(n);
    for (std::size_t i = 0; i < n; ++i) grid[i] = t0 + static_cast<double>(i) * dt_s;
    AlignedHop h;
    h.kickoff = kick;
    h.kickoff.t_s = 0.0;
    for (std::size_t i = 0; i < r.leg_command_N.size(); ++i) {
      const double t = r.leg_command_N.t_s[i];
      // Commands from before the release belong to no hop (the simulator drops them too).
      if (t >= t0 && t <= end) {
        h.command_t_s.push_back(t - t0);
        h.command_N.push_back(r.leg_command_N.v[i].x());
      }
    }
    h.body = Resample(path, grid, r.source);
    h.body_recorded = body.has_value();
    h.body_x0_m = body ? StandingX(*body, t0) : 0.0;
    auto view = [&](const Stream& stream, std::size_t outliers) {
      StreamView v = ViewStream(stream, grid, t0, kStandingS);
      v.outliers = outliers;
      return v;
    };
    if (body) h.body_view = view(*body, body_outliers);
    if (foot) {
      h.foot = Resample(*foot, grid, r.source), h.foot_x0_m = StandingX(*foot, t0);
      h.foot_view = view(*foot, foot_outliers);
    }
    if (wrench) h.foot_wrench = Resample(*wrench, grid, r.source), h.wrench_view = view(*wrench, 0);
    if (imu) h.imu = Resample(*imu, grid, r.source), h.imu_view = view(*imu, 0);
    if (joint) {
      h.leg_joint.emplace();
      for (const Eigen::Vector3d& q : Resample(*joint, grid, r.source)) h.leg_joint->push_back(q.x());
      h.joint_view = view(*joint, 0);
    }
    a.t_s.resize(n);
    for (std::size_t i = 0; i < n; ++i) a.t_s[i] = static_cast<double>(i) * dt_s;
    // The flight kept: up to max_flight_s after the take-off (never fewer than min_samples in all).
    if (std::isfinite(max_flight_s)) {
      const std::size_t takeoff = TakeoffIndex(a.t_s, h.body);
      const auto keep =
          std::max(min_samples, takeoff + 1 + static_cast<std::size_t>(std::floor(max_flight_s / dt_s + 1e-9)));
      if (takeoff > 0 && keep < n) {
        a.t_s.resize(keep);
        h.body.resize(keep);
        if (h.foot) h.foot->resize(keep);
        if (h.foot_wrench) h.foot_wrench->resize(keep);
        if (h.imu) h.imu->resize(keep);
        if (h.leg_joint) h.leg_joint->resize(keep);
        for (std::optional<StreamView>* v : {&h.body_view, &h.foot_view, &h.wrench_view, &h.imu_view, &h.joint_view}) {
          if (*v) Truncate(**v, keep, a.t_s[keep - 1]);
        }
        h.command_t_s.erase(std::upper_bound(h.command_t_s.begin(), h.command_t_s.end(), a.t_s.back()),
                            h.command_t_s.end());
        h.command_N.resize(h.command_t_s.size());
      }
    }
    a.hop = std::move(h);
    out.push_back(std::move(a));
  }
  return out;
}

}  // namespace granular_hopper::diagnosis
