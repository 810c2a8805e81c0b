// One hop of the robot: release, stance, take-off, ballistic flight to touch-down, and its figures.
#pragma once

#include <optional>
#include <string>

#include "granular_hopper/robot/hopper_dynamics.h"

namespace granular_hopper::robot {

enum class RobotPhase { kStanding = 0, kStance, kFlight, kLanded, kStuck };
const char* RobotPhaseName(RobotPhase phase);

struct HopOptions {
  double max_stance_s = 0.5;       // no take-off by then: the robot is stuck (efficiency 0)
  double flight_settle_s = 0.005;  // integrated after take-off (leg hitting its stop) before the ballistic flight
};

/// Figures of one hop. Efficiency = kinetic energy of the centre of mass after take-off / energy the drive used
/// up to take-off (the paper's index); 0 when the robot never takes off (took_off false).
struct HopResult {
  bool took_off = false;
  double efficiency = 0.0;
  double kinetic_energy_J = 0.0;        // (1/2) M |v_com|^2 at take-off
  double total_kinetic_energy_J = 0.0;  // including rotation and the leg's own motion
  double energy_used_J = 0.0;
  double takeoff_time_s = 0.0;
  Vec2 takeoff_velocity_mps = Vec2::Zero();  // of the centre of mass, world (x forward, z up)
  double takeoff_angle_rad = 0.0;            // of that velocity above the horizontal
  double slip_m = 0.0;                       // horizontal travel of the sole centre from release to take-off
  double sinkage_m = 0.0;                    // deepest sole point during stance, below the initial surface
  double standing_sinkage_m = 0.0;           // sinkage under the robot's weight before release
  double peak_foot_force_N = 0.0;            // largest bed force on the foot (normal and friction)
  double mean_mu_eff = 0.0;                  // sum |F_t| dt / sum N dt over the stance
  double jump_height_m = 0.0;                // ballistic apex of the centre of mass above its take-off height
  double jump_distance_m = 0.0;              // centre of mass, ballistic, back to its take-off height
  double landing_x_m = 0.0;                  // sole centre at touch-down, from its position at release
  double flight_time_s = 0.0;                // take-off to touch-down
  double touchdown_pitch_rad = 0.0;
  double normal_work_J = 0.0;    // work of the bed's normal forces on the foot up to take-off (< 0: lost to the bed)
  double friction_work_J = 0.0;  // work of friction up to take-off (< 0: lost sliding)
};

/// Steps a hop one physics step at a time (the ROS node publishes between steps); SimulateHop runs it through.
class Hop {
 public:
  /// Stands the robot at kick-off angle theta (thrust from the horizontal, forward) and releases the leg.
  Hop(HopperDynamics& robot, double kick_angle_rad, LegDrive drive,
      const std::optional<core::KickoffProfile>& profile = std::nullopt, HopOptions options = {});
  /// One physics step in stance or settle; the ballistic flight is solved in closed form once settled.
  void Step();
  bool Done() const { return phase_ == RobotPhase::kLanded || phase_ == RobotPhase::kStuck; }
  RobotPhase phase() const { return phase_; }
  const HopResult& result() const { return result_; }
  const HopperDynamics& robot() const { return robot_; }

 private:
  void RecordTakeoff();
  void Fly();
  HopperDynamics& robot_;
  HopOptions options_;
  RobotPhase phase_ = RobotPhase::kStance;
  HopResult result_;
  HopResult at_takeoff_;
  bool settling_ = false;
  double settle_start_s_ = 0.0;
  double release_sole_x_m_ = 0.0;
  double sum_ft_dt_ = 0.0, sum_n_dt_ = 0.0;
};

HopResult SimulateHop(HopperDynamics& robot, double kick_angle_rad, LegDrive drive,
                      const std::optional<core::KickoffProfile>& profile = std::nullopt, HopOptions options = {});

}  // namespace granular_hopper::robot
