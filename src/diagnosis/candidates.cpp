#include "granular_hopper/diagnosis/candidates.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <nlopt.hpp>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::diagnosis {

namespace {

// Inclined drive angles closer than this are one node of a friction table [deg].
constexpr double kAngleResolutionDeg = 0.5;
constexpr std::size_t kMaxTableNodes = 4;

std::vector<double> InclinedAngles(const Dataset& data) {
  std::vector<double> deg;
  for (const TrialData& t : data.trials) {
    const double d = t.angle_rad * 180.0 / M_PI;
    if (d > 90.0 - kAngleResolutionDeg) continue;
    if (std::none_of(deg.begin(), deg.end(), [&](double e) { return std::abs(e - d) < kAngleResolutionDeg; }))
      deg.push_back(std::round(d * 10.0) / 10.0);
  }
  std::sort(deg.begin(), deg.end());
  if (deg.size() > kMaxTableNodes) {
    const double lo = deg.front(), hi = deg.back();
    deg.clear();
    for (std::size_t i = 0; i < kMaxTableNodes; ++i)
      deg.push_back(std::round((lo + (hi - lo) * static_cast<double>(i) / (kMaxTableNodes - 1)) * 10.0) / 10.0);
  }
  return deg;
}

// The fewest trials any of the nodes' angles has.
std::size_t MinTrialsPerAngle(const Dataset& data, const std::vector<double>& nodes) {
  std::size_t fewest = data.trials.size();
  for (double node : nodes) {
    std::size_t n = 0;
    for (const TrialData& t : data.trials) {
      if (std::abs(t.angle_rad * 180.0 / M_PI - node) < kAngleResolutionDeg) ++n;
    }
    fewest = std::min(fewest, n);
  }
  return fewest;
}

// A term with one coefficient is also fitted from where a global derivative-free search (NLopt's DIRECT-L, the
// others held) over four decades around its default fits best: from the default alone, a fit can stall in a
// minimum the existing parameters make for it. 40 points place it within ~10 % (15 left a hop's joint damping
// seen by an IMU alone in a minimum where the bed's spring had halved); each costs one simulation of the trials.
struct ScanData {
  const Dataset* data;
  const Model* start;
  const std::string* param;
  double v0;
  int* simulations;
};

double ScanCost(const std::vector<double>& e, std::vector<double>& /*grad*/, void* data) {
  const auto* d = static_cast<const ScanData*>(data);
  Model sc = *d->start;
  try {
    SetRomParameter(sc, *d->param, d->v0 * std::pow(10.0, e[0]));
    if (d->simulations) ++*d->simulations;
    return ScaledNrmse(*d->data, sc);
  } catch (const std::exception&) {
    return HUGE_VAL;  // a value the model refuses or cannot integrate is no start
  }
}

Model ScannedStart(const Dataset& dataset, const Model& start, const CandidateTerm& term, int* simulations,
                   double* best_nrmse) {
  *best_nrmse = HUGE_VAL;
  if (term.params.size() != 1) return start;
  ScanData data{&dataset, &start, &term.params.front(), GetRomParameter(start, term.params.front()), simulations};
  nlopt::opt opt(nlopt::GN_DIRECT_L, 1);
  opt.set_lower_bounds(std::vector<double>{-2.0});
  opt.set_upper_bounds(std::vector<double>{2.0});
  opt.set_min_objective(ScanCost, &data);
  opt.set_maxeval(40);
  std::vector<double> e{0.0};
  double cost = 0.0;
  try {
    opt.optimize(e, cost);
  } catch (const std::exception&) {
    // NLopt signals its own limits by throwing; e holds its best point.
  }
  Model best = start;
  if (std::isfinite(cost)) {
    SetRomParameter(best, term.params.front(), data.v0 * std::pow(10.0, e[0]));
    *best_nrmse = cost;
  }
  return best;
}

std::string NodeName(double deg) { return "friction.mu@" + core::FormatShort(deg); }

}  // namespace

double Bic(const std::vector<double>& channel_rss, const std::vector<std::size_t>& channel_count, std::size_t k,
           const std::vector<double>& information) {
  double bic = 0.0, n = 0.0;
  for (std::size_t c = 0; c < channel_rss.size() && c < channel_count.size(); ++c) {
    if (channel_count[c] == 0) continue;
    const double nc = static_cast<double>(channel_count[c]);
    const double effective = c < information.size() ? information[c] * nc : nc;
    bic += effective * std::log(std::max(channel_rss[c] / nc, kResolution * kResolution));
    n += effective;
  }
  return bic + static_cast<double>(k) * std::log(std::max(n, 1.0));
}

std::vector<std::string> FittedWith(const std::vector<std::string>& existing, const CandidateTerm& term) {
  std::vector<std::string> names;
  for (const std::string& p : existing) {
    if (std::find(term.replaces.begin(), term.replaces.end(), p) == term.replaces.end()) names.push_back(p);
  }
  for (const std::string& p : term.params) {
    if (std::find(names.begin(), names.end(), p) == names.end()) names.push_back(p);
  }
  return names;
}

std::vector<CandidateTerm> MissingTerms(const Model& model, const Dataset& data) {
  const RomTerrainConfig& t = model.terrain();
  std::vector<CandidateTerm> out;
  for (const rom::RomLawSpec& law : rom::RomLawTable()) {
    if (*law.term == '\0' || rom::IsEnabled(law, t)) continue;
    // A law that shapes another (the plastic branch unloads the spring's load) needs that one on.
    const rom::RomLawSpec* needed = *law.requires ? rom::FindLaw(law.requires) : nullptr;
    if (needed && !rom::IsEnabled(*needed, t)) continue;
    CandidateTerm c;
    c.term = law.term;
    for (const rom::RomParameterSpec& p : law.parameters) {
      if (p.candidate) c.params.push_back(rom::ParameterName(law, p));
    }
    out.push_back(c);
  }
  // The robot's own physics the config leaves out: losses in the linkage.
  if (model.IsRobot()) {
    for (const RobotParameterSpec& p : RobotParameterTable()) {
      if (*p.term == '\0' || GetRomParameter(model, p.name) != 0.0) continue;
      CandidateTerm c;
      c.term = p.term;
      c.params = {p.name};
      out.push_back(c);
    }
  }
  if (t.friction.enabled && t.friction.mode == "fixed") {
    const std::vector<double> nodes = InclinedAngles(data);
    if (nodes.size() >= 2) {
      CandidateTerm c;
      c.term = "angle_dependent_friction";
      c.replaces = {"friction.mu"};
      c.angles_deg = nodes;
      // A table has a free node per angle: a fold that drops an angle's only trial cannot predict it. With one trial
      // at some inclined angle, the smooth two-coefficient law is the candidate; it predicts angles it has not seen.
      if (MinTrialsPerAngle(data, nodes) >= 2) {
        c.form = "table";
        for (double d : nodes) c.params.push_back(NodeName(d));
      } else {
        c.form = "power";
        c.params = {"friction.mu_max", "friction.exponent"};
      }
      out.push_back(c);
    }
  }
  return out;
}

CandidateTerm DiscoveredTerm(const std::string& name, const std::vector<rom::ExtraTerm>& terms) {
  CandidateTerm c;
  c.term = name;
  c.source = "discovered";
  c.extra = terms;
  for (const rom::ExtraTerm& e : terms) c.params.push_back("extra_terms." + e.name());
  return c;
}

Model WithTerm(const Model& model, const CandidateTerm& term) {
  Model sc = model;
  RomTerrainConfig& t = sc.terrain();
  if (term.source == "discovered") {
    for (const rom::ExtraTerm& e : term.extra) {
      if (rom::FindExtraTerm(t, e.name()) >= 0)
        throw core::InvalidArgument("the model already has an extra term named '" + e.name() + "'");
      t.extra_terms.push_back(e);
    }
    return sc;
  }
  if (term.term == "angle_dependent_friction" && term.form == "power") {
    t.friction.enabled = true;
    t.friction.mode = "power";
    // mu_max cos(theta): the fixed coefficient at 0 deg, falling to none at 90 deg.
    t.friction.mu_max = std::max(t.friction.mu, 0.05);
    t.friction.exponent = 1.0;
    return sc;
  }
  if (term.term == "angle_dependent_friction") {
    if (term.angles_deg.empty()) throw core::InvalidArgument("angle_dependent_friction needs the table's angles");
    t.friction.enabled = true;
    t.friction.mode = "table";
    t.friction.table_angle_deg = term.angles_deg;
    // Every node starts at the fixed coefficient: the fit starts from the model it extends.
    t.friction.table_mu.assign(term.angles_deg.size(), std::max(t.friction.mu, 0.05));
    return sc;
  }
  if (const RobotParameterSpec* p = FindRobotTerm(term.term)) {
    SetRomParameter(sc, p->name, p->start);
    return sc;
  }
  const rom::RomLawSpec* law = rom::LawOfTerm(term.term);
  if (!law) throw core::InvalidArgument("unknown candidate term '" + term.term + "'");
  law->enabled(t) = true;
  for (const rom::RomParameterSpec& p : law->parameters) {
    // The parameters the term fits start from the config's value, or from the table's start if that is unusable;
    // the others are refinements of the law the term leaves out.
    if (!p.candidate) {
      p.slot(t) = 0.0;
    } else if (!(p.slot(t) > 0.0)) {
      p.slot(t) = p.start;
    }
  }
  return sc;
}

std::vector<TermFit> SearchTerms(const Dataset& data, const Model& base, const std::vector<std::string>& existing,
                                 double base_bic, const std::vector<CandidateTerm>& extra, const Progress& progress,
                                 int* simulations) {
  std::vector<TermFit> out;
  std::vector<CandidateTerm> terms = MissingTerms(base, data);
  terms.insert(terms.end(), extra.begin(), extra.end());
  for (std::size_t i = 0; i < terms.size(); ++i) {
    if (progress)
      progress("fitting " + terms[i].term + " (" + std::to_string(i + 1) + " of " + std::to_string(terms.size()) + ")");
    const std::vector<std::string> names = FittedWith(existing, terms[i]);
    TermFit f;
    f.term = terms[i].term;
    f.candidate = terms[i];
    const auto started = std::chrono::steady_clock::now();
    const int simulations_before = simulations ? *simulations : 0;
    try {
      const Model start = WithTerm(base, terms[i]);
      f.full = Recalibrate(data, start, names);
      if (simulations) *simulations += f.full.evaluations;
      double scanned_nrmse = HUGE_VAL;
      const Model scanned = ScannedStart(data, start, terms[i], simulations, &scanned_nrmse);
      // A second fit from the scan's best point only if that point, with the others held, is already better than
      // where the first fit ended: otherwise it cannot end lower than the first.
      if (terms[i].params.size() == 1 && scanned_nrmse < f.full.nrmse_after &&
          GetRomParameter(scanned, terms[i].params[0]) != GetRomParameter(start, terms[i].params[0])) {
        Recalibration other = Recalibrate(data, scanned, names);
        if (simulations) *simulations += other.evaluations;
        if (other.nrmse_after < f.full.nrmse_after) f.full = std::move(other);
      }
    } catch (const std::exception& e) {
      // A term whose start the model refuses is no candidate for these trials; the others still are.
      f.delta_bic = std::numeric_limits<double>::infinity();
      f.failure = e.what();
      out.push_back(f);
      continue;
    }
    for (const std::string& p : terms[i].params) f.parameters[p] = f.full.values.at(p);
    f.nrmse = f.full.nrmse_after;
    f.bic = Bic(f.full.channel_rss_after, f.full.channel_count, names.size(), data.Information());
    f.delta_bic = f.bic - base_bic;
    // A fit that failed outright (every step refused) supports nothing; NaN must not reach the ordering.
    if (!std::isfinite(f.delta_bic)) f.delta_bic = std::numeric_limits<double>::infinity();
    if (progress) {
      // What each candidate costs, so that a user waiting on a long search sees where the time goes.
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      progress("  " + terms[i].term + ": delta BIC " + core::FormatShort(f.delta_bic) + " over " +
               std::to_string(names.size()) + " parameters" +
               (simulations ? ", " + std::to_string(*simulations - simulations_before) + " simulations" : "") + " in " +
               core::FormatShort(seconds) + " s");
    }
    out.push_back(f);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const TermFit& a, const TermFit& b) { return a.delta_bic < b.delta_bic; });
  return out;
}

}  // namespace granular_hopper::diagnosis
