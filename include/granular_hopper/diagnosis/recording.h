// Recorded trials as the diagnosis reads them (input and alignment), independent of ROS.
//
// A plate trial is the schema of standard topics a real rig can write: the drive's force on the plate, the pose of
// its bottom-face centre and, optionally, the force the bed exerts on it; world frame, z up, SI units, the bed
// surface at z = 0 at the start. Times are the messages' header stamps. Alignment puts every trial on a common
// grid whose t = 0 is the drive's onset, which removes a constant offset between the rig's clock and the trial's.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "granular_hopper/core/kickoff_profile.h"

namespace granular_hopper::diagnosis {

/// One recorded topic: header stamps [s] and a 3-vector per stamp.
struct Stream {
  std::string topic;
  std::vector<double> t_s;
  std::vector<Eigen::Vector3d> v;
  std::size_t size() const { return t_s.size(); }
};

struct PlateRecording {
  std::string source;               // where it came from (a bag path), named in every error
  Stream command_N;                 // force the drive applies to the plate
  Stream position_m;                // position of the plate's bottom-face centre
  std::optional<Stream> terrain_N;  // force of the bed on the plate, when recorded
  std::string config_yaml;          // the model the recording was simulated with, if it says
};

/// What a stream's three components hold, and the largest magnitude a real rig records in each: beyond it a value is
/// a broken logger or a unit slip, not a trial (a component a stream leaves at zero has the limit 0).
struct StreamLimits {
  std::array<const char*, 3> name;
  std::array<double, 3> max_abs;
  std::array<const char*, 3> unit;
};
// Positions up to 1e7 m: a rig logging in UTM has northings that large.
inline constexpr StreamLimits kPositionLimits{{"x", "y", "z"}, {1e7, 1e7, 1e7}, {"m", "m", "m"}};
inline constexpr StreamLimits kPlanarPoseLimits{{"x", "z", "pitch"}, {1e7, 1e7, 1e4}, {"m", "m", "rad"}};
// Forces 10 x the largest kick-off (core::kMaxKickForceN), so that a sensor's spike still passes.
inline constexpr StreamLimits kForceLimits{{"F_x", "F_y", "F_z"}, {1e5, 1e5, 1e5}, {"N", "N", "N"}};
inline constexpr StreamLimits kPlanarWrenchLimits{{"F_x", "F_z", "moment"}, {1e5, 1e5, 1e4}, {"N", "N", "N m"}};
// Beyond any MEMS IMU's range (a few hundred g, a few thousand deg/s).
inline constexpr StreamLimits kPlanarImuLimits{
    {"specific force x", "specific force z", "pitch rate"}, {1e4, 1e4, 1e3}, {"m/s^2", "m/s^2", "rad/s"}};
// Joint angles are not wrapped: a multi-turn encoder may count turns.
inline constexpr StreamLimits kJointLimits{{"position", "y", "z"}, {1e4, 0.0, 0.0}, {"rad", "", ""}};
inline constexpr StreamLimits kLegCommandLimits{{"leg_force", "y", "z"}, {1e5, 0.0, 0.0}, {"N", "", ""}};

/// Throws core::InvalidArgument naming source, topic and the stamp: fewer than min_samples samples, a stamp or value
/// that is not finite, a value beyond its limits (naming the component, its value and the limit), or a stamp earlier
/// than the one before it.
void ValidateStream(const Stream& s, const std::string& source, std::size_t min_samples, const StreamLimits& limits);

/// Stamp of the drive's onset: the last sample at or below threshold_fraction of the peak force magnitude before
/// the force first rises above it. Throws if the force never rises, or is already above it at the first sample
/// (the recording starts after the onset).
double DriveOnset(const Stream& command, const std::string& source, double threshold_fraction = 1e-3);

/// Linear interpolation of s at the grid times (at a stamp several samples share, the last of them); throws if a grid
/// time lies outside the stream's span (by more than rounding: a grid that ends on the last stamp is inside it). The
/// diagnosis uses it only to place a trial's phases; what it compares is a StreamView's samples.
std::vector<Eigen::Vector3d> Resample(const Stream& s, const std::vector<double>& grid_s, const std::string& source);

/// The median spacing of increasing stamps (0 for fewer than two distinct ones) [s].
double MedianSpacing(const std::vector<double>& t_s);
/// Consecutive samples further apart than this many median spacings are a gap.
constexpr double kGapSpacings = 1.5;

/// Noise standard deviation of a sampled signal, from the median absolute third difference (robust to the few kinks
/// of contact; a smooth signal's third difference is far below the noise at recording rates); over several runs,
/// their third differences pooled (never one across a gap). 0 with fewer than 5 differences.
double EstimateNoise(const std::vector<double>& x);
double EstimateNoise(const std::vector<std::vector<double>>& runs);

/// What the diagnosis keeps of one recorded stream: its samples on the trial's grid without interpolating any, the
/// samples it recorded at rest before t = 0 (what its noise is estimated from), and what was missing or dropped.
struct StreamView {
  std::string topic;
  // Per grid slot: the sample whose stamp is nearest the slot's time within half a grid step, if there is one (none
  // in a gap, or between the samples of a stream slower than the grid), and its stamp less the slot's time.
  std::vector<Eigen::Vector3d> v;
  std::vector<double> offset_s;
  std::vector<std::uint8_t> present;
  double spacing_s = 0.0;     // the stream's median sample spacing
  std::size_t recorded = 0;   // samples within the grid's span
  std::size_t unslotted = 0;  // of those, how many shared a slot with a nearer one (a stream faster than the grid)
  std::size_t outliers = 0;   // samples dropped as outliers (DropOutliers), over the whole stream
  std::vector<std::pair<double, double>>
      gaps;  // [t_start, t_end] on the grid's clock of each gap longer than 2 samples
  std::vector<std::vector<Eigen::Vector3d>> rest;  // runs of consecutive samples at rest before t = 0
  std::size_t slots() const { return present.size(); }
};

/// A stream seen on the grid (times on the stream's clock; t0_s is the grid's t = 0 on it) with the samples recorded
/// within rest_s before t0_s as its rest. A gap is a spacing of more than 1.5 median spacings.
StreamView ViewStream(const Stream& s, const std::vector<double>& grid_s, double t0_s, double rest_s);

/// Drops a pose stream's outliers (a marker swap: one pose metres or radians off where its neighbours agree) and
/// returns how many. A sample is one when it lies farther from the median of the lines through its neighbour pairs
/// (up to three either side) than 20 times the stream's noise (from third differences, floored at 5 % of the
/// component's spread) plus 6 times those lines' median distance from their median (what the motion's curvature
/// gives; one spoilt line, a second swap next to it, does not move it). Components 0 to 2 are tested; a stream of
/// fewer than 7 samples is left as it is.
std::size_t DropOutliers(Stream& s);

/// The kick-off of a recorded hop: when the drive was released and how (granular_hopper/KickoffProfile).
struct HopKickoff {
  enum class Drive { kConfigured = 0, kForceProfile = 1, kSpring = 2 };  // the message's DRIVE_* values
  double t_s = 0.0;        // the release: when the command reached the robot (its record time)
  double angle_rad = 0.0;  // kick-off angle from the horizontal, (0, pi/2]
  Drive drive = Drive::kConfigured;
  std::optional<core::KickoffProfile> profile;  // the force profile, for any drive but the spring's
};

/// A recorded robot session, one or more hops (docs/recordings.md): the body's pose or an IMU on the body required
/// (either determines the motion from the robot's standing start), the rest optional. Poses are (x, z, planar angle
/// counter-clockwise from x towards z, i.e. nose-up positive) in the world.
struct HopRecording {
  std::string source;
  std::vector<HopKickoff> kickoffs;   // /kickoff, one hop each
  Stream leg_command_N;               // /hopper/leg_command: x = leg force, at the times they were applied
  std::optional<Stream> body_pose;    // /hopper/body_pose: base_link
  std::optional<Stream> foot_pose;    // /hopper/foot_pose: the sole centre
  std::optional<Stream> foot_wrench;  // /hopper/foot_wrench: (F_x [N], F_z [N], moment about the sole centre [N m])
  // /hopper/imu: (specific force along the body's x and z [m/s^2], pitch rate nose-up [rad/s]) of an IMU at the body
  // origin with base_link's axes (robot::ImuBetween).
  std::optional<Stream> imu;
  // /joint_states: each named joint's position [rad] in x (y, z zero), as an encoder reads it.
  std::map<std::string, Stream> joints;
  std::string config_yaml;  // the model it was simulated with, if it says
};

/// One hop on its own uniform grid, t = 0 at its release; the grid ends at the recorded touch-down (or at the next
/// kick-off, or where a stream ends).
struct AlignedHop {
  HopKickoff kickoff;                          // its t_s is 0
  std::vector<double> command_t_s, command_N;  // leg commands since release (zero-order hold)
  // The body's pose per grid sample, pitch unwrapped: recorded, or, for a recording with an IMU but no body pose,
  // dead-reckoned from the IMU (body_recorded false), which then places the phases but is no channel of its own.
  std::vector<Eigen::Vector3d> body;
  bool body_recorded = true;
  std::optional<std::vector<Eigen::Vector3d>> foot, foot_wrench, imu;
  std::optional<std::vector<double>> leg_joint;  // the leg's first joint (the hip), unwrapped
  // Where the body and the sole centre stood at the release (x [m]): the mean over the standing samples of the
  // last 0.1 s before it, so that a single noisy sample does not offset the slip of the whole hop.
  double body_x0_m = 0.0, foot_x0_m = 0.0;
  // The recorded streams as the diagnosis compares them (absent where not recorded; body only when recorded).
  std::optional<StreamView> body_view, foot_view, wrench_view, imu_view, joint_view;
};

/// A trial on its own uniform grid, t = 0 at the drive's onset. For a hop only source, clock_offset_s and t_s are
/// used (the hop itself is in `hop`).
struct AlignedTrial {
  std::string source;
  double clock_offset_s = 0.0;  // recorded stamp of t = 0
  std::vector<double> t_s;
  std::vector<Eigen::Vector3d> command_N, position_m;
  std::optional<std::vector<Eigen::Vector3d>> terrain_N;
  std::optional<StreamView> position_view, terrain_view;  // a plate trial's streams as the diagnosis compares them
  std::optional<AlignedHop> hop;
};

/// Validates every stream (at least min_samples each), drops the pose's outliers, finds the onset, and resamples all
/// streams at dt_s from the onset to the end of the shortest stream (and views the pose and the bed's force on that
/// grid, their rest the samples before the onset). Throws core::InvalidArgument naming what is wrong.
AlignedTrial Align(const PlateRecording& r, double dt_s, std::size_t min_samples = 10);

/// The sample at which a hop takes off: where its body rises fastest (the height's slope over +-3 ms peaks as the leg
/// leaves the ground), before its highest point; 0 for a hop that never rises (n >= 3; body (x, z, pitch)).
std::size_t TakeoffIndex(const std::vector<double>& t_s, const std::vector<Eigen::Vector3d>& body);

/// The body's path (x, z, pitch) dead-reckoned from an IMU's planar samples (specific force along the body's x and z,
/// pitch rate) from the release at t0_s up to t_end_s, relative to where the body stood: at rest before it, its pitch
/// and gravity read from the mean specific force of the samples in the standing_s before t0_s (so a rover on another
/// planet needs no gravity given). One sample per IMU sample from the last one at or before t0_s; its topic is the
/// IMU's with " (dead-reckoned)". Throws core::InvalidArgument naming the stream if no sample lies at or before t0_s
/// or the standing force is zero.
Stream DeadReckonBody(const Stream& imu, double t0_s, const std::string& source, double standing_s = 0.1,
                      double t_end_s = HUGE_VAL);

/// The flight kept by default after take-off [s]. The flight is ballistic: the take-off state sets all of it, and
/// its first 0.1 s measure that state to well below the pose noise. Later samples add nothing the model can learn
/// about the bed or the robot, but they multiply an error in the take-off's pitch rate by the flight time, until a
/// 0.1 % error in a fitted parameter outweighs every residual of the stance.
constexpr double kDefaultFlightS = 0.1;

/// The joint whose child is the leg's first link, as the shipped URDF names it (robot::HopperUrdfNames).
inline const char* const kDefaultLegJoint = "hip";

/// Each hop of a robot recording aligned on its release (a recording of n kick-offs gives n trials, named
/// "SOURCE#k" when there are several), up to max_flight_s after its take-off (infinity: the whole flight); of the
/// recorded joints, leg_joint's (the model's first leg joint). Throws core::InvalidArgument naming the recording,
/// the topic and the stamp: no kick-off, neither a body pose nor an IMU, a hop whose streams do not cover its release
/// (an IMU without a body pose must also record the robot standing before it: its gravity gives the start pitch),
/// fewer than min_samples after it, joints recorded without leg_joint.
std::vector<AlignedTrial> AlignHops(const HopRecording& r, double dt_s, std::size_t min_samples = 10,
                                    double max_flight_s = kDefaultFlightS,
                                    const std::string& leg_joint = kDefaultLegJoint);

}  // namespace granular_hopper::diagnosis
