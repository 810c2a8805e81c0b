// Open term discovery: physics the model has no law for, found in the bed's force.
//
// From each trial the bed's force along the drive axis is estimated (from /plate/terrain_wrench when recorded, else
// by inverse dynamics of the pose: m a - drive - m g, in weak form against smooth test functions so that the pose is
// never differentiated twice) against the model's own force, for the report. The regression itself works in the
// recordings' own channels, where their noise is white and known: the residual of the recorded channels is
// regressed on each library column's effect on them (a linearized output error: one probe simulation per column),
// the model's existing parameters' effects projected out, by forward selection under BIC with simpler columns
// preferred, bagged over resamples of the trials (the inclusion probability of each column, as ensemble SINDy
// reports it). The library: depth, crater depth, velocity and its square, slip velocity, acceleration, signs,
// functions of the angle, products up to degree two, each in either direction and phase. The strongest features become
// a candidate extra term, named when its shape is a known effect of granular intrusion (KnownEffects()), "unnamed"
// otherwise.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "granular_hopper/diagnosis/dataset.h"
#include "granular_hopper/diagnosis/model.h"
#include "granular_hopper/rom/extra_term.h"

namespace granular_hopper::diagnosis {

/// A named effect of granular intrusion: what a discovered term is called when its shape is this one.
struct KnownEffect {
  const char* name;
  const char* family;  // the ROM law's term it generalizes ("" for physics the ROM has no law for)
  const char* meaning;
  rom::TermDirection direction;
  std::vector<std::vector<rom::Feature>> shapes;  // feature products that are this effect (dimensionless factors aside)
  bool one_phase_only = false;                    // the effect is these shapes acting only moving in or only out
};
const std::vector<KnownEffect>& KnownEffects();
/// The effect a term's shape is, or "unnamed".
std::string NameOf(const rom::ExtraTerm& term);
/// The family of a term name (a named law's term, or a known effect's family; the name itself otherwise), so that two
/// forms of one physics are not called confounded.
std::string FamilyOf(const std::string& term);

/// One column of the library: a product of features, a direction and the phases it acts in.
struct LibraryColumn {
  std::vector<rom::Feature> features;
  rom::TermDirection direction = rom::TermDirection::kNormal;
  bool moving_in = true, moving_out = true;
  std::string Label() const;
};
std::vector<LibraryColumn> FeatureLibrary();

struct DiscoveryOptions {
  int bags = 24;                 // resamples of the trials
  std::size_t max_features = 3;  // columns a term may combine
  double inclusion = 0.6;        // a column enters the candidate when at least this share of the bags selects it
  double min_delta_bic = 10.0;   // a column is selected when it lowers the regression's BIC by more than this
  unsigned seed = 7;
};

struct Discovery {
  std::vector<rom::ExtraTerm> terms;               // the candidate (empty: nothing found)
  std::string name;                                // of the strongest term: a KnownEffects() name or "unnamed"
  std::string formula;                             // every term's formula, joined
  std::map<std::string, double> inclusion;         // per column label selected in any bag: its inclusion probability
  std::map<std::string, double> effect_inclusion;  // per known effect (direction:name): any of its columns
  double residual_nrmse = 0.0, explained_nrmse = 0.0;  // the residual the regression sees (beyond the existing
                                                       // parameters), and what the terms explain of it
  double residual_rms_N = 0.0, sigma_N = 0.0;  // the bed's force residual estimated along the axis, and its noise
  std::size_t rows = 0;                        // test functions (a hop's: samples) of that estimate
  std::string force_source;                    // what that estimate is from, in words
  std::string why_not;                         // when nothing is found
};

/// Discovers a candidate term from the model's force residual, the `existing` parameters re-fitted alongside (their
/// force sensitivities are projected out). Term names are prefixed with `prefix` (unique in the model's extra_terms).
Discovery Discover(const Dataset& data, const Model& model, const std::vector<std::string>& existing,
                   const DiscoveryOptions& options = {}, const std::string& prefix = "discovered",
                   int* simulations = nullptr);

}  // namespace granular_hopper::diagnosis
