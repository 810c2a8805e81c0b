// Issue 5, step 4 (first part): re-fit the model's existing parameters to recorded trials, by least squares (Ceres).
// A mismatch that this explains is miscalibration; only what survives it can be missing physics.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "granular_hopper/diagnosis/compare.h"

namespace granular_hopper::diagnosis {

/// The ROM parameters a recalibration may move (config key under terrain.): spring.stiffness, damper.damping,
/// inertial.drag, inertial.depth_gain, plasticity.unloading_stiffness, added_mass.mass_per_depth, friction.mu, and
/// friction.mu@ANGLE_DEG for the friction table's entry at that angle (degrees as written in the table).
double GetRomParameter(const PlateScenario& sc, const std::string& name);
/// Throws InvalidArgument naming an unknown parameter or a value out of its range (positive; friction coefficients <=
/// 2).
void SetRomParameter(PlateScenario& sc, const std::string& name, double value);
/// The parameters whose law the config enables and that are positive (friction.mu only in fixed mode).
std::vector<std::string> FittableRomParameters(const PlateScenario& sc);

struct Recalibration {
  std::map<std::string, double> values;          // fitted
  double nrmse_before = 0.0, nrmse_after = 0.0;  // root mean square over trials and channels of the NRMSE
  int iterations = 0;                            // over every solve
  int evaluations = 0;                           // simulations of the whole trial set
  // Sum of squared scaled residuals per channel (ChannelNames(true) order; 0 and count 0 for an absent channel).
  std::vector<double> channel_rss_before, channel_rss_after;
  std::vector<std::size_t> channel_count;
  PlateScenario scenario;  // the model with the fitted values
};

/// Each channel's scale (ChannelNames order, all four): 1 / its largest recorded range over the trials, not per
/// trial: a channel that barely moves in one trial (slip at 90 deg) would otherwise be noise magnified to order one.
std::vector<double> ChannelScales(const std::vector<AlignedTrial>& trials);
/// RMS over every trial, channel and sample of scale x (recorded - simulated).
double ScaledNrmse(const std::vector<AlignedTrial>& trials, const PlateScenario& model,
                   const std::vector<double>& scale);

/// How far a fit goes. Fits whose BIC are compared need the tight default: over n ~ 1e3 residuals a fit stopped 1 %
/// short of its optimum shifts a BIC by ~10. Held-out predictions and bootstrap refits can stop earlier.
struct FitSettings {
  double function_tolerance = 1e-10;  // relative cost change that ends the fit
  int max_iterations = 100;           // per solve
  int restarts = 3;                   // further solves from the result while they still lower the cost
};

/// Fits the named parameters (positive, in smooth bounded log coordinates that keep them within 1e-3x to 1e3x of
/// the model's value, friction coefficients at most 2) to every trial's channels at once with Ceres, each channel
/// scaled by `scale` (empty: ChannelScales of these trials).
Recalibration Recalibrate(const std::vector<AlignedTrial>& trials, const PlateScenario& model,
                          const std::vector<std::string>& names, const std::vector<double>& scale = {},
                          const FitSettings& settings = {});

}  // namespace granular_hopper::diagnosis
