// Issue 5, step 4 (first part): re-fit the model's existing parameters to recorded trials, by least squares (Ceres).
// A mismatch that this explains is miscalibration; only what survives it can be missing physics.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "granular_hopper/diagnosis/compare.h"

namespace granular_hopper::diagnosis {

/// The ROM parameters a recalibration may move (config key under terrain.): spring.stiffness, damper.damping,
/// inertial.drag, inertial.depth_gain, plasticity.unloading_stiffness, friction.mu.
double GetRomParameter(const PlateScenario& sc, const std::string& name);
/// Throws InvalidArgument naming an unknown parameter or a value out of its range (positive; friction.mu <= 2).
void SetRomParameter(PlateScenario& sc, const std::string& name, double value);
/// The parameters whose law the config enables (friction.mu only in fixed mode).
std::vector<std::string> FittableRomParameters(const PlateScenario& sc);

struct Recalibration {
  std::map<std::string, double> values;          // fitted
  double nrmse_before = 0.0, nrmse_after = 0.0;  // root mean square over trials and channels of the NRMSE
  int iterations = 0;
  bool converged = false;
  PlateScenario scenario;  // the model with the fitted values
};

/// Fits the named parameters (positive, fitted in log space so they stay positive, within 1e-3x to 1e3x of the
/// model's value) to every trial's channels at once, each channel scaled by its largest recorded range over the
/// trials.
Recalibration Recalibrate(const std::vector<AlignedTrial>& trials, const PlateScenario& model,
                          const std::vector<std::string>& names);

}  // namespace granular_hopper::diagnosis
