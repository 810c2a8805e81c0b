// The seam between the robot's dynamics and a terrain that is simulated on its own, step for step (the DEM bed):
// the robot tells the bed where its foot is at the end of each step, the bed tells the robot what it does to the
// foot. The reduced-order terrain stays inside HopperDynamics (its inertial terms enter the mass matrix), so this
// interface only carries the rigid foot's motion and the bed's wrench on it.
#pragma once

#include <memory>
#include <string>

#include "granular_hopper/core/plate_backend.h"
#include "granular_hopper/robot/leg_linkage.h"

namespace granular_hopper::robot {

/// The foot's pose and twist in the robot's world W (x forward, z up, the bed's surface under the standing foot at
/// z = 0), at the centre So of its sole.
struct FootMotion {
  Vec2 p_WSo = Vec2::Zero();
  double angle_rad = 0.0;  // foot pitch, counter-clockwise in x-z (nose up)
  Vec2 v_WSo = Vec2::Zero();
  double w_radps = 0.0;
};

/// The bed's wrench on the foot from its latest evaluation.
struct FootLoad {
  Vec2 F_So_W = Vec2::Zero();  // force on the foot [N], world
  double M_So_Nm = 0.0;        // moment about So [N m], counter-clockwise in x-z
  int contacts = 0;            // grains touching the foot
};

class FootBed {
 public:
  virtual ~FootBed() = default;
  /// A fresh bed, with the foot at rest at `pose` just above it: the bed places W so that the highest grain under
  /// the sole is at z = 0 (the sole at z = 0 then rests on it). The load is evaluated there.
  virtual void Reset(const FootMotion& pose) = 0;
  /// One time step of the bed, with the foot moved to `at_end` (its pose and twist at the end of the step): the
  /// grains' forces are evaluated there and Load() returns them.
  virtual void Advance(const FootMotion& at_end) = 0;
  virtual const FootLoad& Load() const = 0;
  virtual double TimeStep() const = 0;
  /// Longest time the standing robot is given to settle on the bed [s].
  virtual double SettleTimeMax() const = 0;
  virtual std::unique_ptr<FootBed> Clone() const = 0;
  /// One line for logs.
  virtual std::string Describe() const = 0;
  /// The grains in W (origin subtracted), v_norm relative to the foot's velocity.
  virtual core::ParticleView Grains() const = 0;
  /// Grains moving with the foot (eq. 2's v_norm above the threshold) [kg].
  virtual double AddedMass() const = 0;
};

}  // namespace granular_hopper::robot
