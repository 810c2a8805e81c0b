// Is what a model leaves of the recordings noise? The residual test system identification applies to a fitted model
// (MATLAB's `resid`): per channel and phase, the residual's size against the recordings' own noise and its
// whiteness (Ljung-Box over the first lags). A verdict that says nothing is missing must pass it.
#pragma once

#include <string>
#include <vector>

#include "granular_hopper/diagnosis/compare.h"
#include "granular_hopper/diagnosis/dataset.h"
#include "granular_hopper/diagnosis/recalibrate.h"

namespace granular_hopper::diagnosis {

struct ResidualTestOptions {
  int max_lag = 10;             // autocorrelation lags of the whiteness test
  double alpha = 1e-3;          // its significance level
  double size_tolerance = 0.5;  // unexplained RMS, in noise units, that a cell may carry and still be noise
  // Beyond this a cell fails however white it looks: no estimated noise level is this far off, and one sample metres
  // off (a marker swap the outlier test missed) is "white".
  double gross_size = 3.0;
  std::size_t min_samples = 10;  // cells with fewer samples are not tested
};

/// One channel x phase cell, pooled over the trials that have it.
struct CellTest {
  std::string channel;
  Phase phase = Phase::kLoading;
  std::size_t samples = 0;
  double rms = 0.0;    // of the residual, in the channel's unit
  double noise = 0.0;  // the noise sigma it is measured against (the trials' own, floored at kResolution of the range)
  double size = 0.0;   // unexplained RMS in noise units: sqrt(max(0, mean square / noise^2 - 1))
  double ljung_box_q = 0.0, ljung_box_dof = 0.0, p_value = 1.0;  // whiteness
  bool passes = true;
  double t_start_s = 0.0, t_end_s = 0.0;  // the located window: where its excess over the noise concentrates
  std::vector<std::string> trials;        // the trials whose own cell fails
};

struct ResidualTest {
  bool passes = true;
  std::vector<CellTest> cells;  // every tested cell, channel then phase order
  int worst = -1;               // the failing cell with the largest size (or -1)
  /// Root mean square of the residuals in noise units over every tested cell.
  double size_overall = 0.0;
};

/// Tests the residuals of `sims` (one per trial, a model's re-simulations) against the dataset's noise.
/// With `fault`, the simulations are seen through that recording fault at `value` first.
ResidualTest TestResiduals(const Dataset& data, const std::vector<Resimulation>& sims,
                           const ResidualTestOptions& options = {}, const MeasurementModel* fault = nullptr,
                           double value = 0.0);

/// Upper tail of the chi-square distribution with k degrees of freedom (Wilson-Hilferty), for the whiteness test.
double ChiSquareUpperTail(double x, double k);

}  // namespace granular_hopper::diagnosis
