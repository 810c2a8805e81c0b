// The seam between the simulator and the terrain physics: the node and the tools drive a plate through this
// interface and do not know whether the reduced-order model or the DEM computes it.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "granular_hopper/core/plate_state.h"

namespace granular_hopper::core {

/// Read-only view of a backend's grains, in the frame of PlateState (origin: where the plate rested).
struct ParticleView {
  const std::vector<Eigen::Vector3d>* x = nullptr;  // positions in the backend's own frame
  const std::vector<Eigen::Vector3d>* v = nullptr;
  const std::vector<double>* radius = nullptr;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // subtract from x to get the PlateState frame
  double added_mass_threshold = 0.5;                 // v_norm above which a grain moves with the plate
  double v_norm_floor_mps = 0.0;  // eq. 2 divides by max(|v_plate|, this)^2, so v_norm stays bounded as it stops
  std::size_t size() const { return x ? x->size() : 0; }
};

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
  /// The grains, for backends that have them (empty view otherwise).
  virtual ParticleView Grains() const { return {}; }
};

}  // namespace granular_hopper::core
