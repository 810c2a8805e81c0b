#include "granular_hopper/diagnosis/candidates.h"

#include <algorithm>
#include <cmath>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::diagnosis {

namespace {

std::size_t ResidualCount(const std::vector<AlignedTrial>& trials) {
  std::size_t n = 0;
  for (const AlignedTrial& a : trials) n += a.t_s.size() * ChannelNames(a.terrain_N.has_value()).size();
  return n;
}

double Bic(double nrmse, std::size_t n, std::size_t k) {
  // nrmse is the RMS of the scaled residuals, so RSS / n = nrmse^2.
  const double nn = static_cast<double>(n);
  return nn * std::log(std::max(nrmse * nrmse, 1e-300)) + static_cast<double>(k) * std::log(nn);
}

void EnsurePositive(PlateScenario& sc, const std::string& name, double fallback) {
  if (!(GetRomParameter(sc, name) > 0.0)) SetRomParameter(sc, name, fallback);
}

}  // namespace

std::vector<CandidateTerm> MissingTerms(const PlateScenario& model) {
  const RomTerrainConfig& t = model.terrain;
  std::vector<CandidateTerm> out;
  if (!t.damper.enabled) out.push_back({"viscous_damping", {"damper.damping"}});
  if (!t.inertial.enabled) {
    out.push_back({"velocity_squared_drag", {"inertial.drag"}});
    out.push_back({"added_mass", {"inertial.drag", "inertial.depth_gain"}});
  }
  if (!t.plasticity.enabled) out.push_back({"plastic_deformation", {"plasticity.unloading_stiffness"}});
  if (!t.spring.enabled) out.push_back({"depth_dependent_resistance", {"spring.stiffness"}});
  return out;
}

PlateScenario WithTerm(const PlateScenario& model, const CandidateTerm& term) {
  PlateScenario sc = model;
  RomTerrainConfig& t = sc.terrain;
  if (term.term == "viscous_damping") {
    t.damper.enabled = true;
    EnsurePositive(sc, "damper.damping", 1.0);
  } else if (term.term == "velocity_squared_drag" || term.term == "added_mass") {
    t.inertial.enabled = true;
    EnsurePositive(sc, "inertial.drag", 100.0);
    // A drag that does not grow with depth has no co-moving mass: depth gain 0 unless it is the term.
    if (term.term == "velocity_squared_drag") {
      t.inertial.depth_gain_Ns2_per_m3 = 0.0;
    } else {
      EnsurePositive(sc, "inertial.depth_gain", 100.0);
    }
  } else if (term.term == "plastic_deformation") {
    t.plasticity.enabled = true;
    EnsurePositive(sc, "plasticity.unloading_stiffness", 1e6);
  } else if (term.term == "depth_dependent_resistance") {
    t.spring.enabled = true;
    EnsurePositive(sc, "spring.stiffness", 100.0);
  } else {
    throw core::InvalidArgument("unknown candidate term '" + term.term + "'");
  }
  return sc;
}

TermSearch SearchMissingTerms(const std::vector<AlignedTrial>& trials, const PlateScenario& model,
                              const std::vector<std::string>& existing) {
  const std::size_t n = ResidualCount(trials);
  TermSearch s;
  s.recalibrated = Recalibrate(trials, model, existing);
  s.bic_recalibrated = Bic(s.recalibrated.nrmse_after, n, existing.size());
  for (const CandidateTerm& term : MissingTerms(model)) {
    std::vector<std::string> names = existing;
    for (const std::string& p : term.params) {
      if (std::find(names.begin(), names.end(), p) == names.end()) names.push_back(p);
    }
    const Recalibration fit = Recalibrate(trials, WithTerm(s.recalibrated.scenario, term), names);
    TermFit f;
    f.term = term.term;
    for (const std::string& p : term.params) f.parameters[p] = fit.values.at(p);
    f.nrmse = fit.nrmse_after;
    f.bic = Bic(fit.nrmse_after, n, names.size());
    f.delta_bic = f.bic - s.bic_recalibrated;
    s.fits.push_back(f);
  }
  std::sort(s.fits.begin(), s.fits.end(), [](const TermFit& a, const TermFit& b) { return a.delta_bic < b.delta_bic; });
  return s;
}

}  // namespace granular_hopper::diagnosis
