// Issue 5, steps 3-6: the whole diagnosis of recorded trials against a model. Locate the mismatch, separate
// miscalibration from missing physics, name the missing term (or say that two cannot be told apart), and score
// every model on the trials it was fitted to and on the trials it was not (leave one trial out).
#pragma once

#include <functional>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "granular_hopper/diagnosis/candidates.h"

namespace granular_hopper::diagnosis {

struct DiagnosisOptions {
  std::vector<std::string> existing;  // parameters to recalibrate; empty: every one the model enables
  double support_bic = 10.0;  // a fit is supported when it lowers BIC by more than this ("very strong", Kass-Raftery)
  double confound_bic = 6.0;  // two supported terms whose BIC differ by less than this cannot be told apart
  int bootstrap = 20;         // resamples of the trials for the 95 % intervals (0: none)
  unsigned seed = 1;          // of the bootstrap
  std::size_t max_terms = 2;  // terms added one after another while each is supported
  double window_fraction = 0.5;  // the located window: where the residual's moving RMS exceeds this of its peak
  void Validate() const;         // throws InvalidArgument naming the bad value
};

/// Root mean square of the scaled residuals, on the trials fitted to and on held-out trials (each trial predicted
/// by the model fitted to the others; NaN with a single trial).
struct FitScore {
  double train_nrmse = std::numeric_limits<double>::quiet_NaN();
  double heldout_nrmse = std::numeric_limits<double>::quiet_NaN();
};

/// Where the mismatch concentrates: the channel and phase with the largest share of the squared residual, its
/// time window, and the trials that carry it.
struct Mismatch {
  std::string channel;
  core::HopPhase phase = core::HopPhase::kLoading;
  double share = 0.0;  // of the residual sum of squares over every channel, phase and trial
  double t_start_s = 0.0, t_end_s = 0.0;
  std::vector<std::string> trials;  // those with at least half the largest trial's residual in that channel
  struct PerTrial {
    std::string source;
    double angle_deg = 0.0;
    double nrmse = 0.0;  // of that channel over the whole trial
  };
  std::vector<PerTrial> by_trial;
  std::vector<std::vector<Residual>> residuals;  // per trial: every channel x phase (ResidualsByPhase)
};

struct MissingTerm {
  std::string term;
  std::map<std::string, double> parameters;
  std::map<std::string, std::pair<double, double>> ci95;  // bootstrap over trials (empty with bootstrap = 0)
  double delta_bic = 0.0;                                 // against the model without it, recalibrated
};

/// A trial that would tell two confounded terms apart: the design on which their fitted models differ most.
struct SeparatingTrial {
  double angle_deg = 0.0, f_max_N = 0.0, t_end_s = 0.0;
  double depth_difference_m = 0.0, slip_difference_m = 0.0;  // RMS difference of the two models' predictions
  double noise_ratio = 0.0;  // that difference over the recorded noise level (0 when no noise is measurable)
};

struct Diagnosis {
  std::string verdict;  // missing_physics, parameters_only, consistent or confounded
  Mismatch mismatch;    // of the model the verdict is about: recalibrated for missing physics, baseline otherwise
  std::map<std::string, double> recalibrated;  // existing parameters, re-fitted without any new term
  double delta_bic_recalibrated = 0.0;         // recalibrated against the model as given
  FitScore baseline, recalibrated_fit, augmented;
  std::vector<MissingTerm> missing_physics;  // terms added, in order
  std::vector<TermFit> candidates;           // first search round, best first
  std::vector<std::string> confounded_with;  // the terms that cannot be told apart
  SeparatingTrial separating_trial;          // when confounded
  std::vector<double> noise_nrmse;           // per channel (ChannelNames order), estimated from the recordings
  std::vector<std::string> channels;
  std::vector<std::string> reasoning;  // one line per decision, for the report
  PlateScenario baseline_model, recalibrated_model, final_model;
  // Leave-one-trial-out: model k was fitted without trial k.
  std::vector<PlateScenario> heldout_recalibrated, heldout_final;
  int simulations = 0;  // trial-set evaluations over every fit
};

/// Diagnoses the trials against the model. Throws InvalidArgument for no trials, bad options or a model with
/// nothing to fit.
Diagnosis Diagnose(const std::vector<AlignedTrial>& trials, const PlateScenario& model,
                   const DiagnosisOptions& options = {}, const Progress& progress = nullptr);

/// Noise standard deviation of a uniformly sampled signal, from the median absolute third difference (robust to
/// the few kinks of contact; a smooth signal's third difference is far below the noise at recording rates).
double EstimateNoise(const std::vector<double>& x);

/// Where the residuals of `sim` (one per trial) concentrate; channels scaled as in the fits.
Mismatch Locate(const std::vector<AlignedTrial>& trials, const std::vector<Resimulation>& sims,
                double window_fraction = 0.5);

}  // namespace granular_hopper::diagnosis
