// Candidate physics terms the model's config leaves out, each added through the ROM law
// that carries it and fitted together with the existing parameters; compared by the Bayesian information criterion.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "granular_hopper/diagnosis/recalibrate.h"
#include "granular_hopper/rom/extra_term.h"

namespace granular_hopper::diagnosis {

/// A candidate physics term: one of the ROM's laws the config switches off (named), an angle-dependent friction, or
/// extra terms the discovery found in the force residual.
struct CandidateTerm {
  std::string term;                   // viscous_damping, velocity_squared_drag, added_mass, plastic_deformation,
                                      // depth_dependent_resistance, angle_dependent_friction, or a discovered
                                      // term's name (a KnownEffects() name or "unnamed")
  std::string source = "named";       // "named" (a law of the table) or "discovered"
  std::vector<std::string> params;    // its own parameters (SetRomParameter names)
  std::vector<std::string> replaces;  // existing parameters it takes the place of (friction.mu for a table)
  std::vector<double> angles_deg;     // angle_dependent_friction: the table's nodes
  std::string form;                   // angle_dependent_friction: "table" or "power"
  std::vector<rom::ExtraTerm> extra;  // discovered: the terms added to terrain.extra_terms
};

/// A discovered candidate: its extra terms, fitted by their coefficients' magnitudes.
CandidateTerm DiscoveredTerm(const std::string& name, const std::vector<rom::ExtraTerm>& terms);

/// The candidates whose law the model's config has switched off (a term already in the model is no candidate).
/// angle_dependent_friction is one when the model's friction is a fixed coefficient and the trials are driven at
/// two or more inclined angles (one inclined angle cannot tell mu(theta) from a recalibrated fixed mu; at 90 deg
/// the plate does not slide): a table with a node at each distinct inclined angle (at most four, evenly spread).
std::vector<CandidateTerm> MissingTerms(const Model& model, const Dataset& data);
/// The model with the candidate's law switched on (its coefficients as the config has them, or a default if zero;
/// a friction table starts at the fixed coefficient).
Model WithTerm(const Model& model, const CandidateTerm& term);
/// The parameters fitted with the term: the existing ones, less those it replaces, then its own.
std::vector<std::string> FittedWith(const std::vector<std::string>& existing, const CandidateTerm& term);

/// BIC of a fit with k parameters under Gaussian noise of its own unknown variance in each channel:
/// sum over channels of n_c ln(max(RSS_c / n_c, kResolution^2)), plus k ln(n). One pooled variance would let a
/// noisy channel that no parameter affects (slip at 90 deg) drown the evidence in the others. With `information`
/// (per channel, Dataset::Information()), each channel's samples count as that fraction of independent ones.
double Bic(const std::vector<double>& channel_rss, const std::vector<std::size_t>& channel_count, std::size_t k,
           const std::vector<double>& information = {});

using Progress = std::function<void(const std::string&)>;

struct TermFit {
  std::string term;
  std::map<std::string, double> parameters;  // the term's own, fitted
  double nrmse = 0.0;
  double bic = 0.0;        // Bic() of the fit, k = parameters fitted
  double delta_bic = 0.0;  // against the model without the term (< 0: the term is supported; +inf: the fit failed)
  CandidateTerm candidate;
  Recalibration full;   // the whole fit: every parameter, and the model with them
  std::string failure;  // why the fit could not run (delta_bic is then +inf)
};

/// One round of the search: every term `base` lacks, fitted on top of it with `existing` re-fitted alongside, its
/// BIC against base_bic (the BIC of `base` with `existing` fitted). Best (lowest delta_bic) first.
/// `extra` are candidates beyond MissingTerms (the discovered ones).
std::vector<TermFit> SearchTerms(const Dataset& data, const Model& base, const std::vector<std::string>& existing,
                                 double base_bic, const std::vector<CandidateTerm>& extra = {},
                                 const Progress& progress = nullptr, int* simulations = nullptr);

}  // namespace granular_hopper::diagnosis
