// Issue 5, step 5 (first part): named physics terms the model's config leaves out, each added through the ROM law
// that carries it and fitted together with the existing parameters; compared by the Bayesian information criterion.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "granular_hopper/diagnosis/recalibrate.h"

namespace granular_hopper::diagnosis {

/// A term of the vocabulary and the ROM law that adds it.
struct CandidateTerm {
  std::string term;                 // viscous_damping, velocity_squared_drag, added_mass, plastic_deformation,
                                    // depth_dependent_resistance
  std::vector<std::string> params;  // its own parameters (SetRomParameter names)
};

/// The candidates whose law the model's config has switched off (a term already in the model is no candidate).
std::vector<CandidateTerm> MissingTerms(const PlateScenario& model);
/// The model with the candidate's law switched on (its coefficients as the config has them, or a default if zero).
PlateScenario WithTerm(const PlateScenario& model, const CandidateTerm& term);

struct TermFit {
  std::string term;
  std::map<std::string, double> parameters;  // the term's own, fitted
  double nrmse = 0.0;
  double bic = 0.0;        // n ln(RSS / n) + k ln(n) over the scaled residuals, k = parameters fitted
  double delta_bic = 0.0;  // against the recalibrated model without the term (< 0: the term is supported)
};

struct TermSearch {
  Recalibration recalibrated;  // existing parameters only
  double bic_recalibrated = 0.0;
  std::vector<TermFit> fits;  // best (lowest delta_bic) first
};

/// Recalibrates the existing parameters `existing`, then fits each missing term with them.
TermSearch SearchMissingTerms(const std::vector<AlignedTrial>& trials, const PlateScenario& model,
                              const std::vector<std::string>& existing);

}  // namespace granular_hopper::diagnosis
