// The seam between the simulator and the terrain physics: the node and the tools drive a plate through this
// interface and do not know whether the reduced-order model or the DEM computes it.
#pragma once

#include <string>

#include "granular_hopper/core/plate_state.h"

namespace granular_hopper::core {

class PlateBackend {
 public:
  virtual ~PlateBackend() = default;
  /// Fresh terrain; the plate at rest with its bottom face on the surface; drive axis at angle_rad from the
  /// horizontal, pointing down and forward. The plate is free only along that axis.
  virtual void Reset(double angle_rad) = 0;
  /// Advances one TimeStep() with the given drive force along the axis [N]. Throws SimulationError when the
  /// state stops being finite.
  virtual void Step(double drive_force_N) = 0;
  virtual double TimeStep() const = 0;
  virtual const PlateState& State() const = 0;
  /// One line for logs, e.g. "ROM terrain: spring, damper, inertial, plasticity, friction fixed mu=0.5".
  virtual std::string Describe() const = 0;
};

}  // namespace granular_hopper::core
