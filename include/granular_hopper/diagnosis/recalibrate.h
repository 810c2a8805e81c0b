// Re-fit the model's existing parameters to recorded trials, by least squares (Ceres).
// A mismatch that this explains is miscalibration; only what survives it can be missing physics.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "granular_hopper/diagnosis/compare.h"
#include "granular_hopper/diagnosis/dataset.h"

namespace granular_hopper::diagnosis {

/// The ROM parameters a recalibration may move (config key under terrain.): spring.stiffness, damper.damping,
/// inertial.drag, inertial.depth_gain, plasticity.unloading_stiffness, added_mass.mass_per_depth, friction.mu, and
/// friction.mu@ANGLE_DEG for the friction table's entry at that angle (degrees as written in the table); for a robot
/// also its own (RobotParameterTable(): robot.spring.stiffness, ...).
double GetRomParameter(const Model& sc, const std::string& name);
/// Throws InvalidArgument naming an unknown parameter or a value out of its range (positive; friction coefficients <=
/// 2).
void SetRomParameter(Model& sc, const std::string& name, double value);
/// The parameters whose law the config enables and that are positive (friction.mu only in fixed mode); for a robot
/// also the robot parameters fitted by default.
std::vector<std::string> FittableRomParameters(const Model& sc);

struct Recalibration {
  std::map<std::string, double> values;                     // fitted
  std::map<std::string, std::pair<double, double>> bounds;  // the range each was fitted in
  double nrmse_before = 0.0, nrmse_after = 0.0;             // root mean square over trials and channels of the NRMSE
  double cost_after = 0.0;                                  // sum of squared scaled residuals, after
  int iterations = 0;                                       // over every solve
  int evaluations = 0;                                      // simulations of the whole trial set
  // Sum of squared scaled residuals per channel (ChannelNames(true) order; 0 and count 0 for an absent channel).
  std::vector<double> channel_rss_before, channel_rss_after;
  std::vector<std::size_t> channel_count;
  Model scenario;  // the model with the fitted values
};

/// Residuals below this fraction of a channel's recorded range count as a match: re-simulating a trial from its
/// own recorded (sampled) command reproduces it to ~1e-4, so a noise-free recording must not make that
/// difference "significant".
constexpr double kResolution = 1e-3;

/// How much the recordings see each parameter: the chi-square (each channel against its trial's noise, floored at
/// kResolution of its range) between the model and the model with that parameter 10 % larger (10 % smaller where
/// larger is refused); infinity when neither can be simulated. One simulation of the trial set per name and one of
/// the model.
std::vector<double> TenPercentChiSquares(const Dataset& data, const Model& model,
                                         const std::vector<std::string>& names);

/// RMS over every trial, channel and sample of the dataset's scale x (recorded - simulated).
double ScaledNrmse(const Dataset& data, const Model& model);
/// How far a fit goes. Fits whose BIC are compared need the tight default: over n ~ 1e3 residuals a fit stopped 1 %
/// short of its optimum shifts a BIC by ~10. Held-out predictions and bootstrap refits can stop earlier.
struct FitSettings {
  double function_tolerance = 1e-10;  // relative cost change that ends the fit
  int max_iterations = 100;           // per solve
  int restarts = 3;                   // further solves from the result while they still lower the cost
  // A robot's fit from far away: its best-seen parameters first (see Recalibrate). A refit that starts at a fit's
  // optimum (a held-out fold, a bootstrap resample) needs no staging.
  bool staged = true;
};

/// A recording fault fitted along with the model's parameters: it maps what the model says onto what the faulty
/// recording would read (a delayed pose, a channel's gain), so that the recordings and their noise are left as they
/// are. Its coordinate is positive within [lo, hi]; its value is the coordinate less `offset` (a delay of either sign
/// is fitted as delay + offset).
struct MeasurementModel {
  std::string name;  // measurement.pose_delay, measurement.gain@depth, ...
  double start = 0.0, lo = 0.0, hi = 0.0, offset = 0.0;
  /// Transforms a trial's simulated channels (ChannelNames order) in place, at the fault's value.
  std::function<void(double value, const TrialData& trial, std::vector<std::vector<double>>& simulated)> apply;
};

/// Sum of squared scaled residuals and their count per channel (ChannelNames(true) order) of a model (seen through
/// a recording fault at `value`, when given).
void ChannelRss(const Dataset& data, const Model& model, std::vector<double>* rss, std::vector<std::size_t>* count,
                const MeasurementModel* measurement = nullptr, double value = 0.0);

/// Fits the named parameters (positive, in smooth bounded log coordinates that keep them within 1e-3x to 1e3x of
/// the model's value and inside their law's range) to every trial's channels at once with Ceres, each channel scaled
/// by the dataset's scale; with `measurement`, its value too (values[measurement->name] is the fitted value).
Recalibration Recalibrate(const Dataset& data, const Model& model, const std::vector<std::string>& names,
                          const FitSettings& settings = {}, const MeasurementModel* measurement = nullptr);

}  // namespace granular_hopper::diagnosis
