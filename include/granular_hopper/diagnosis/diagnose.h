// The whole diagnosis of recorded trials against a model. Locate the mismatch, separate miscalibration and faulty
// measurement from missing physics, name the missing term (one of the ROM's laws, or one discovered in the force
// residual), or say that two cannot be told apart, and score every model on the trials it was fitted to and on the
// trials it was not (leave one trial out). "Nothing is missing" is said only when what is left passes the residual
// test against the recordings' own noise.
#pragma once

#include <functional>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "granular_hopper/diagnosis/candidates.h"
#include "granular_hopper/diagnosis/dataset.h"
#include "granular_hopper/diagnosis/discovery.h"
#include "granular_hopper/diagnosis/measurement.h"
#include "granular_hopper/diagnosis/residual_test.h"

namespace granular_hopper::diagnosis {

struct DiagnosisOptions {
  std::vector<std::string> existing;  // parameters to recalibrate; empty: every one the model enables
  double support_bic = 10.0;  // a fit is supported when it lowers BIC by more than this ("very strong", Kass-Raftery)
  double confound_bic = 6.0;  // two supported terms whose BIC differ by less than this cannot be told apart
  int bootstrap = 20;         // resamples of the trials for the 95 % intervals (0: none)
  unsigned seed = 1;          // of the bootstrap
  std::size_t max_terms = 2;  // terms added one after another while each is supported
  double window_fraction = 0.5;  // the located window: where the residual's moving RMS exceeds this of its peak
  bool discover = true;          // also search the force residual for terms the ROM has no law for
  bool measurement = true;       // also try a pose delay and a channel's scale error
  // A term must explain at least this share of the held-out residual power above the noise: a term that takes a
  // sliver off a model-form error it cannot capture is not a discovery.
  double min_explained_excess = 0.1;
  // A fitted parameter this far (either way) from the config's value is flagged as suspect.
  double suspect_factor = 3.0;
  ResidualTestOptions residual_test;
  DiscoveryOptions discovery;
  void Validate() const;  // throws InvalidArgument naming the bad value
};

/// Root mean square of the scaled residuals, on the trials fitted to and on held-out trials (each trial predicted
/// by the model fitted to the others; NaN with a single trial).
struct FitScore {
  double train_nrmse = std::numeric_limits<double>::quiet_NaN();
  double heldout_nrmse = std::numeric_limits<double>::quiet_NaN();
  std::string heldout_note;  // why heldout_nrmse was not computed, where that is by design
};

/// Where the mismatch concentrates: the channel and phase with the largest share of the squared residual, its
/// time window, and the trials that carry it.
struct Mismatch {
  std::string channel;
  Phase phase = Phase::kLoading;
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
  std::string source;   // named (a law of the ROM) or discovered
  std::string formula;  // discovered: the extra terms' formulas
  std::map<std::string, double> parameters;
  std::map<std::string, std::pair<double, double>> ci95;  // bootstrap over trials (empty with bootstrap = 0)
  double delta_bic = 0.0;                                 // against the model without it, recalibrated
  double heldout_gain = 0.0, heldout_gain_spread = 0.0;   // held-out NRMSE before - after, and its bootstrap sd
};

/// What the residual test still finds after the final model: a channel x phase cell that is not noise.
struct Unexplained {
  std::string channel;
  Phase phase = Phase::kLoading;
  double t_start_s = 0.0, t_end_s = 0.0;
  std::vector<std::string> trials;
  double size = 0.0;  // unexplained RMS in noise units
};

/// A fitted parameter the fit likely bent to make up for physics it does not have.
struct Suspect {
  std::string parameter;
  double value = 0.0, config_value = 0.0;
  std::string reason;
  // BIC rise when it alone is set back to the config's value: below the support threshold the recordings barely
  // constrain it (an unidentified parameter wandering, not one bent to fit).
  double delta_bic_reset = 0.0;
  bool constrained = true;
};

/// A recording fault found instead of physics.
struct MeasurementFault {
  std::string kind;     // pose_delay or channel_scale
  std::string channel;  // channel_scale: which
  double estimate = 0.0;
  double delta_bic = 0.0;
};

/// A trial that would tell two confounded terms apart: the design on which their fitted models differ most.
struct SeparatingTrial {
  double angle_deg = 0.0, f_max_N = 0.0, t_end_s = 0.0;  // a spring-released hop: the kick-off angle alone
  // A hop may need a leg command from the rover's controller (a spring loaded again in stance): its force and window.
  double command_N = 0.0, command_start_s = 0.0, command_end_s = 0.0;
  // RMS difference of the two models' predictions: of depth and slip; of a hop's body x and height.
  double depth_difference_m = 0.0, slip_difference_m = 0.0;
  double noise_ratio = 0.0;  // that difference over the recorded noise level (0 when no noise is measurable)
};

struct Diagnosis {
  std::string verdict;  // missing_physics, parameters_only, consistent, confounded or measurement
  Mismatch mismatch;    // of the model the verdict is about: recalibrated for missing physics, baseline otherwise
  std::map<std::string, double> recalibrated;  // existing parameters, re-fitted without any new term
  // Parameters the model enables that were held at the config's value: a 10 % change moves the recordings' chi-square
  // by less than the support threshold (only when the parameters to fit were not named).
  std::vector<std::string> not_fitted;
  double delta_bic_recalibrated = 0.0;  // recalibrated against the model as given
  FitScore baseline, recalibrated_fit, augmented;
  std::vector<MissingTerm> missing_physics;  // terms added, in order
  std::vector<TermFit> candidates;           // first search round, best first
  std::vector<std::string> confounded_with;  // the terms that cannot be told apart
  SeparatingTrial separating_trial;          // when confounded
  std::vector<double> noise_nrmse;           // per channel (ChannelNames order), estimated from the recordings
  std::vector<std::string> channels;
  ResidualTest baseline_test, recalibrated_test, final_test;  // the residual test of each model
  std::vector<Unexplained> unexplained;       // what the final model leaves that is not noise (empty when it passes)
  std::vector<Suspect> suspect;               // of the final fit's parameters
  std::vector<MeasurementFault> measurement;  // the fault, when the verdict is measurement
  std::vector<MeasurementFit> measurement_candidates;
  Discovery discovery;                 // of the first round: what the force residual says
  std::vector<std::string> reasoning;  // one line per decision, for the report
  Model baseline_model, recalibrated_model, final_model;
  // Leave-one-trial-out: model k was fitted without trial k.
  std::vector<Model> heldout_recalibrated, heldout_final;
  int simulations = 0;  // trial-set evaluations over every fit
};

/// Diagnoses the trials against the model. Throws InvalidArgument for no trials, bad options or a model with
/// nothing to fit.
Diagnosis Diagnose(const Dataset& data, const Model& model, const DiagnosisOptions& options = {},
                   const Progress& progress = nullptr);
Diagnosis Diagnose(const std::vector<AlignedTrial>& trials, const Model& model, const DiagnosisOptions& options = {},
                   const Progress& progress = nullptr);

/// Where the residuals of `sim` (one per trial) concentrate; channels scaled as in the fits.
Mismatch Locate(const Dataset& data, const std::vector<Resimulation>& sims, double window_fraction = 0.5);

}  // namespace granular_hopper::diagnosis
