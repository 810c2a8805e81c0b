#include "granular_hopper/diagnosis/report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/yaml_reader.h"
#include "granular_hopper/diagnosis/discovery.h"

namespace granular_hopper::diagnosis {

using core::FormatShort;

namespace {

std::string Quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string Num(double v) { return std::isfinite(v) ? core::FormatNumber(v) : "null"; }

template <typename Range, typename F>
std::string Join(const Range& r, F f) {
  std::string s;
  for (const auto& x : r) s += (s.empty() ? "" : ", ") + f(x);
  return s;
}

std::string ValueMap(const std::map<std::string, double>& m) {
  return "{" + Join(m, [](const auto& kv) { return Quote(kv.first) + ": " + Num(kv.second); }) + "}";
}

// A held-out score that could not be computed says why, instead of a bare null.
std::string Score(const FitScore& s, std::size_t trials) {
  std::string out = "{\"train_nrmse\": " + Num(s.train_nrmse) + ", \"heldout_nrmse\": " + Num(s.heldout_nrmse);
  if (!std::isfinite(s.heldout_nrmse)) {
    out += ", \"heldout_note\": " +
           Quote(!s.heldout_note.empty() ? s.heldout_note
                 : trials < 2            ? "not computed: with one trial there is none to hold out; record two or more"
                              : "not computed: the held-out trials could not be re-simulated with this model");
  }
  return out + "}";
}

double AngleDeg(const TrialData& t) { return t.angle_rad * 180.0 / M_PI; }

// Per channel any trial records: how its noise was modelled and from what.
std::string NoiseModelsJson(const Dataset& data) {
  std::vector<std::string> items;
  for (std::size_t row = 0; row < data.noise_model.size(); ++row) {
    const bool recorded = std::any_of(data.trials.begin(), data.trials.end(), [&](const TrialData& t) {
      return std::find(t.ids.begin(), t.ids.end(), row) != t.ids.end();
    });
    if (!recorded) continue;
    const NoiseModel& m = data.noise_model[row];
    items.push_back(Quote(data.table()[row].name) + ": {\"kind\": " + Quote(m.kind()) +
                    ", \"order\": " + std::to_string(m.ar.size()) + ", \"ar\": [" + Join(m.ar, Num) +
                    "], \"sigma\": " + Num(m.sigma) + ", \"innovation_sigma\": " + Num(m.innovation_sigma) +
                    ", \"source\": " + Quote(m.source_name()) + ", \"samples\": " + std::to_string(m.samples) + "}");
  }
  return Join(items, [](const std::string& x) { return x; });
}

// Per channel of a trial: how much of the grid's span the recording has, where it has nothing, what was dropped.
std::string CoverageJson(const TrialData& t) {
  std::vector<std::string> items;
  for (std::size_t c = 0; c < t.ids.size() && c < t.coverage.size(); ++c) {
    const ChannelCoverage& v = t.coverage[c];
    items.push_back("{\"channel\": " + Quote(ChannelTable(t.is_hop())[t.ids[c]].name) +
                    ", \"topic\": " + Quote(v.topic) + ", \"slots\": " + std::to_string(v.slots) +
                    ", \"samples\": " + std::to_string(t.observed[c]) +
                    ", \"missing_fraction\": " + Num(v.missing_fraction()) + ", \"spacing_s\": " + Num(v.spacing_s) +
                    ", \"outliers\": " + std::to_string(v.outliers) + ", \"gaps\": [" +
                    Join(v.gaps, [](const auto& g) { return "[" + Num(g.first) + ", " + Num(g.second) + "]"; }) + "]}");
  }
  return Join(items, [](const std::string& x) { return x; });
}

std::string Fixed(double v, int digits) {
  if (!std::isfinite(v)) return "n/a";
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(digits);
  o << v;
  return o.str();
}

std::string Sci(double v) {
  if (!std::isfinite(v)) return "n/a";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3e", v);
  return buf;
}

std::string TestJson(const ResidualTest& t) {
  return "{\"passes\": " + std::string(t.passes ? "true" : "false") + ", \"size_overall\": " + Num(t.size_overall) +
         ", \"cells\": [" +
         Join(t.cells,
              [](const CellTest& c) {
                return "{\"channel\": " + Quote(c.channel) + ", \"phase\": " + Quote(PhaseName(c.phase)) +
                       ", \"samples\": " + std::to_string(c.samples) + ", \"rms\": " + Num(c.rms) +
                       ", \"noise\": " + Num(c.noise) + ", \"size\": " + Num(c.size) +
                       ", \"ljung_box_q\": " + Num(c.ljung_box_q) + ", \"dof\": " + Num(c.ljung_box_dof) +
                       ", \"p_value\": " + Num(c.p_value) + ", \"passes\": " + (c.passes ? "true" : "false") + "}";
              }) +
         "]}";
}

}  // namespace

std::string DiagnosisJson(const Diagnosis& d, const Dataset& data) {
  std::ostringstream j;
  j << "{\n  \"verdict\": " << Quote(d.verdict) << ",\n";
  const Mismatch& m = d.mismatch;
  j << "  \"mismatch\": {\"channel\": " << Quote(m.channel) << ", \"phase\": " << Quote(PhaseName(m.phase))
    << ", \"t_start\": " << Num(m.t_start_s) << ", \"t_end\": " << Num(m.t_end_s) << ", \"trials\": ["
    << Join(m.trials, Quote) << "], \"share\": " << Num(m.share) << ",\n    \"by_trial\": ["
    << Join(m.by_trial,
            [](const Mismatch::PerTrial& t) {
              return "{\"trial\": " + Quote(t.source) + ", \"angle_deg\": " + Num(t.angle_deg) +
                     ", \"nrmse\": " + Num(t.nrmse) + "}";
            })
    << "],\n    \"residuals\": ["
    << Join(m.residuals,
            [](const std::vector<Residual>& trial) {
              return "[" +
                     Join(trial,
                          [](const Residual& r) {
                            return "{\"channel\": " + Quote(r.channel) + ", \"phase\": " + Quote(PhaseName(r.phase)) +
                                   ", \"samples\": " + std::to_string(r.samples) + ", \"rms\": " + Num(r.rms) +
                                   ", \"nrmse\": " + Num(r.nrmse) + ", \"t_start\": " + Num(r.t_start_s) +
                                   ", \"t_end\": " + Num(r.t_end_s) + "}";
                          }) +
                     "]";
            })
    << "]},\n";
  j << "  \"missing_physics\": [" << Join(d.missing_physics, [](const MissingTerm& t) {
    return "{\"term\": " + Quote(t.term) + ", \"family\": " + Quote(FamilyOf(t.term)) +
           ", \"parameters\": " + ValueMap(t.parameters) + ", \"ci95\": {" +
           Join(t.ci95,
                [](const auto& kv) {
                  return Quote(kv.first) + ": [" + Num(kv.second.first) + ", " + Num(kv.second.second) + "]";
                }) +
           "}, \"delta_bic\": " + Num(t.delta_bic) + ", \"source\": " + Quote(t.source) +
           ", \"formula\": " + Quote(t.formula) + ", \"heldout_gain\": " + Num(t.heldout_gain) +
           ", \"heldout_gain_spread\": " + Num(t.heldout_gain_spread) + "}";
  }) << "],\n";
  j << "  \"unexplained\": [" << Join(d.unexplained, [](const Unexplained& u) {
    return "{\"channel\": " + Quote(u.channel) + ", \"phase\": " + Quote(PhaseName(u.phase)) + ", \"window\": [" +
           Num(u.t_start_s) + ", " + Num(u.t_end_s) + "], \"trials\": [" + Join(u.trials, Quote) +
           "], \"size_noise_units\": " + Num(u.size) + "}";
  }) << "],\n";
  j << "  \"residual_test\": {\"baseline\": " << TestJson(d.baseline_test)
    << ",\n    \"recalibrated\": " << TestJson(d.recalibrated_test) << ",\n    \"final\": " << TestJson(d.final_test)
    << "},\n";
  j << "  \"suspect\": [" << Join(d.suspect, [](const Suspect& s) {
    return "{\"parameter\": " + Quote(s.parameter) + ", \"value\": " + Num(s.value) +
           ", \"config_value\": " + Num(s.config_value) + ", \"reason\": " + Quote(s.reason) +
           ", \"delta_bic_reset\": " + Num(s.delta_bic_reset) +
           ", \"constrained\": " + (s.constrained ? "true" : "false") + "}";
  }) << "],\n";
  auto fault = [](const std::string& kind, const std::string& channel, double estimate, double delta_bic) {
    return "{\"kind\": " + Quote(kind) + ", \"channel\": " + Quote(channel) + ", \"estimate\": " + Num(estimate) +
           ", \"unit\": " + Quote(kind == "pose_delay" ? "s" : "") + ", \"delta_bic\": " + Num(delta_bic) + "}";
  };
  j << "  \"measurement\": ["
    << Join(d.measurement, [&](const MeasurementFault& m) { return fault(m.kind, m.channel, m.estimate, m.delta_bic); })
    << "],\n";
  j << "  \"measurement_candidates\": [" << Join(d.measurement_candidates, [&](const MeasurementFit& m) {
    return fault(m.kind, m.channel, m.estimate, m.delta_bic);
  }) << "],\n";
  const Discovery& disc = d.discovery;
  j << "  \"discovery\": {\"name\": " << Quote(disc.name) << ", \"formula\": " << Quote(disc.formula)
    << ", \"inclusion\": " << ValueMap(disc.inclusion) << ", \"residual_rms_N\": " << Num(disc.residual_rms_N)
    << ", \"noise_N\": " << Num(disc.sigma_N) << ", \"residual_nrmse\": " << Num(disc.residual_nrmse)
    << ", \"explained_nrmse\": " << Num(disc.explained_nrmse) << ", \"rows\": " << disc.rows
    << ", \"force_source\": " << Quote(disc.force_source) << ", \"why_not\": " << Quote(disc.why_not) << "},\n";
  j << "  \"outputs\": {\"recalibrated\": \"recalibrated.yaml\", \"augmented\": \"augmented.yaml\"},\n";
  j << "  \"recalibrated\": " << ValueMap(d.recalibrated) << ",\n";
  j << "  \"not_fitted\": [" << Join(d.not_fitted, Quote) << "],\n";
  j << "  \"fit\": {\"baseline\": " << Score(d.baseline, data.size())
    << ", \"recalibrated\": " << Score(d.recalibrated_fit, data.size())
    << ", \"augmented\": " << Score(d.augmented, data.size()) << "},\n";
  j << "  \"confounded_with\": [" << Join(d.confounded_with, Quote) << "],\n";
  if (d.verdict == "confounded") {
    const SeparatingTrial& s = d.separating_trial;
    j << "  \"separating_trial\": {\"angle_deg\": " << Num(s.angle_deg) << ", \"f_max_N\": " << Num(s.f_max_N)
      << ", \"t_end_s\": " << Num(s.t_end_s) << ", \"command_N\": " << Num(s.command_N)
      << ", \"command_start_s\": " << Num(s.command_start_s) << ", \"command_end_s\": " << Num(s.command_end_s)
      << ", \"depth_difference_m\": " << Num(s.depth_difference_m)
      << ", \"slip_difference_m\": " << Num(s.slip_difference_m) << ", \"noise_ratio\": " << Num(s.noise_ratio)
      << "},\n";
  }
  j << "  \"candidates\": [" << Join(d.candidates, [](const TermFit& f) {
    return "{\"term\": " + Quote(f.term) + ", \"delta_bic\": " + Num(f.delta_bic) + ", \"nrmse\": " + Num(f.nrmse) +
           ", \"parameters\": " + ValueMap(f.parameters) + "}";
  }) << "],\n";
  std::map<std::string, double> noise;
  for (std::size_t c = 0; c < d.noise_nrmse.size() && c < d.channels.size(); ++c)
    noise[d.channels[c]] = d.noise_nrmse[c];
  j << "  \"noise_nrmse\": " << ValueMap(noise) << ",\n";
  j << "  \"noise_level\": " << Num(data.noise_total) << ",\n";
  j << "  \"noise_model\": {" << NoiseModelsJson(data) << "},\n";
  j << "  \"trials\": [" << Join(data.trials, [](const TrialData& t) {
    const AlignedTrial& a = t.aligned;
    std::string channels;
    for (std::size_t id : t.ids) channels += (channels.empty() ? "" : ", ") + Quote(ChannelTable(t.is_hop())[id].name);
    return "{\"source\": " + Quote(a.source) + ", \"kind\": " + Quote(t.is_hop() ? "hop" : "plate") +
           ", \"angle_deg\": " + Num(AngleDeg(t)) + ", \"clock_offset_s\": " + Num(a.clock_offset_s) +
           ", \"samples\": " + std::to_string(a.t_s.size()) +
           ", \"terrain_wrench\": " + (a.terrain_N || (a.hop && a.hop->foot_wrench) ? "true" : "false") +
           ", \"channels\": [" + channels + "], \"streams\": [" + CoverageJson(t) + "]}";
  }) << "],\n";
  j << "  \"reasoning\": [" << Join(d.reasoning, Quote) << "],\n";
  j << "  \"simulations\": " << d.simulations << "\n}\n";
  return j.str();
}

std::string DiagnosisReport(const Diagnosis& d, const Dataset& data) {
  std::ostringstream r;
  r << "# Diagnosis: " << d.verdict << "\n\n";
  r << data.size() << " trial(s), " << d.simulations << " simulations of the trial set.\n\n";
  r << "| " << (data.robot ? "hop | kick-off" : "trial | drive") << " angle [deg] | samples | channels | "
    << (data.robot ? "release" : "clock offset") << " [s] |\n|---|---|---|---|---|\n";
  for (const TrialData& t : data.trials) {
    const AlignedTrial& a = t.aligned;
    std::string channels;
    for (std::size_t id : t.ids) channels += (channels.empty() ? "" : ", ") + std::string(data.table()[id].name);
    r << "| " << a.source << " | " << Fixed(AngleDeg(t), 1) << " | " << a.t_s.size() << " | " << channels << " | "
      << Fixed(a.clock_offset_s, 6) << " |\n";
  }
  const Mismatch& m = d.mismatch;
  r << "\n## Where the mismatch is\n\n";
  r << "Model " << (d.verdict == "missing_physics" || d.verdict == "confounded" ? "recalibrated" : "as given")
    << ": the largest share of the squared residual (" << Fixed(100.0 * m.share, 0) << " %) is in **" << m.channel
    << "** during **" << PhaseName(m.phase) << "**, " << Fixed(m.t_start_s, 3) << " to " << Fixed(m.t_end_s, 3)
    << " s after the " << (data.robot ? "release" : "drive's onset") << ", carried by " << m.trials.size() << " of "
    << data.size() << " trials.\n\n";
  r << "| trial | angle [deg] | NRMSE of " << m.channel << " |\n|---|---|---|\n";
  for (const Mismatch::PerTrial& t : m.by_trial)
    r << "| " << t.source << " | " << Fixed(t.angle_deg, 1) << " | " << Sci(t.nrmse) << " |\n";
  // How it varies across trials: the mean over the trials at each drive angle.
  std::map<double, std::pair<double, int>> by_angle;
  for (const Mismatch::PerTrial& t : m.by_trial) {
    auto& [sum, n] = by_angle[std::round(t.angle_deg * 10.0) / 10.0];
    sum += t.nrmse;
    ++n;
  }
  if (by_angle.size() > 1) {
    r << "\nBy " << (data.robot ? "kick-off" : "drive") << " angle (mean NRMSE of " << m.channel << "):";
    for (const auto& [angle, sn] : by_angle) r << " " << Fixed(angle, 0) << " deg " << Sci(sn.first / sn.second) << ";";
    r << "\n";
  }
  r << "\n![residuals](residuals.png)\n\n";
  if (data.robot) {
    const bool poses = std::all_of(data.trials.begin(), data.trials.end(),
                                   [](const TrialData& t) { return t.aligned.hop && t.aligned.hop->body_recorded; });
    if (poses)
      r << "The hops' paths, recorded and re-simulated as given and after:\n\n![hops](trajectory.png)\n\n";
    else
      r << "Not every hop records the body's pose: their motion is compared in the IMU's channels above, and their "
           "phases come from the path dead-reckoned from the IMU (from rest before the release).\n\n";
  }
  r << "## Fits\n\nNRMSE: root mean square of the residuals, each channel divided by its largest recorded range. "
       "Held out: each trial predicted by the model fitted to the others.\n\n";
  r << "| model | train NRMSE | held-out NRMSE |\n|---|---|---|\n";
  r << "| as given | " << Sci(d.baseline.train_nrmse) << " | " << Sci(d.baseline.heldout_nrmse) << " |\n";
  r << "| recalibrated | " << Sci(d.recalibrated_fit.train_nrmse) << " | " << Sci(d.recalibrated_fit.heldout_nrmse)
    << " |\n";
  r << "| with the terms found | " << Sci(d.augmented.train_nrmse) << " | " << Sci(d.augmented.heldout_nrmse)
    << " |\n\n";
  r << "Noise level of the recordings (NRMSE units):";
  for (std::size_t c = 0; c < d.channels.size() && c < d.noise_nrmse.size(); ++c)
    r << (c ? ", " : " ") << d.channels[c] << " " << Sci(d.noise_nrmse[c]);
  r << ".\n\n![held-out fit](heldout.png)\n\n";
  r << "## The recordings' noise and coverage\n\nEach channel's noise is estimated, not assumed: from the samples "
       "recorded at rest before t = 0 (an autoregressive model, its order by BIC) where there are enough of them, else "
       "white from the trials' own high frequencies. Residuals are whitened with it before every fit and test.\n\n"
       "| channel | model | AR coefficients | sigma | innovation sigma | from | samples "
       "|\n|---|---|---|---|---|---|---|\n";
  for (std::size_t row = 0; row < data.noise_model.size(); ++row) {
    const NoiseModel& nm = data.noise_model[row];
    if (nm.samples == 0 && nm.sigma == 0.0) continue;
    std::string ar;
    for (double a : nm.ar) ar += (ar.empty() ? "" : ", ") + FormatShort(a, 4);
    r << "| " << data.table()[row].name << " | " << nm.kind() << " | " << (ar.empty() ? "-" : ar) << " | "
      << FormatShort(nm.sigma, 3) << " " << data.table()[row].unit << " | " << FormatShort(nm.innovation_sigma, 3)
      << " | " << (nm.source == NoiseModel::Source::kRest ? "rest before t = 0" : "high frequencies (white assumed)")
      << " | " << nm.samples << " |\n";
  }
  std::ostringstream gaps;
  for (const TrialData& t : data.trials) {
    for (std::size_t c = 0; c < t.ids.size() && c < t.coverage.size(); ++c) {
      const ChannelCoverage& v = t.coverage[c];
      const double missing = v.missing_fraction();
      // A stream slower than the grid leaves most slots empty by design; what the report names is gaps and drops.
      if (v.gaps.empty() && v.outliers == 0) continue;
      double lost = 0.0;
      std::string where;
      for (const auto& [a, b] : v.gaps) {
        lost += b - a;
        if (where.size() < 200) where += (where.empty() ? "" : ", ") + Fixed(a, 3) + "-" + Fixed(b, 3);
      }
      gaps << "| " << t.source() << " | " << data.table()[t.ids[c]].name << " | " << Fixed(100.0 * missing, 1) << " | "
           << Fixed(lost * 1e3, 0) << " ms in " << v.gaps.size() << " gap(s)" << (where.empty() ? "" : ": ") << where
           << " | " << v.outliers << " |\n";
    }
  }
  if (!gaps.str().empty()) {
    r << "\nGaps in the streams (no interpolation across them: a residual is taken only where a sample was "
         "recorded) and outliers dropped (marker swaps):\n\n| trial | channel | missing of what its rate gives [%] | "
         "gaps [s] | outliers |\n|---|---|---|---|---|\n"
      << gaps.str();
  }
  r << "\n";
  r << "## Is what is left noise?\n\nPer channel and phase of the recording: the residual's RMS against the "
       "recordings' own noise, the unexplained part in noise units (sqrt(mean square / noise^2 - 1)), and its "
       "whiteness (Ljung-Box over the first lags). A cell fails when it is both larger than the noise by more than "
       "the tolerance and not white.\n\n| model | passes | RMS in noise units | failing cells |\n|---|---|---|---|\n";
  for (const auto& [name, t] : {std::pair<const char*, const ResidualTest*>{"as given", &d.baseline_test},
                                {"recalibrated", &d.recalibrated_test},
                                {"final", &d.final_test}}) {
    std::string failing;
    for (const CellTest& c : t->cells) {
      if (!c.passes)
        failing += (failing.empty() ? "" : "; ") + c.channel + "/" + PhaseName(c.phase) + " " + FormatShort(c.size, 3);
    }
    r << "| " << name << " | " << (t->passes ? "yes" : "no") << " | " << Fixed(t->size_overall, 2) << " | "
      << (failing.empty() ? "none" : failing) << " |\n";
  }
  if (!d.unexplained.empty()) {
    r << "\n**Unexplained** by the final model (physics it does not have, found or not):\n\n"
         "| channel | phase | window [s] | trials | size [noise units] |\n|---|---|---|---|---|\n";
    for (const Unexplained& u : d.unexplained) {
      r << "| " << u.channel << " | " << PhaseName(u.phase) << " | " << Fixed(u.t_start_s, 3) << " - "
        << Fixed(u.t_end_s, 3) << " | " << u.trials.size() << " | " << Fixed(u.size, 2) << " |\n";
    }
  }
  if (!d.suspect.empty()) {
    r << "\n**Suspect parameters** (the fit may be bending them to make up for physics it does not have):\n\n"
         "| parameter | fitted | config | why | delta BIC when set back |\n|---|---|---|---|---|\n";
    for (const Suspect& s : d.suspect)
      r << "| " << s.parameter << " | " << FormatShort(s.value) << " | " << FormatShort(s.config_value) << " | "
        << s.reason << (s.constrained ? "" : " (barely constrained by the recordings)") << " | "
        << Fixed(s.delta_bic_reset, 1) << " |\n";
  }
  if (!d.measurement.empty()) {
    r << "\n## Measurement fault\n\n";
    for (const MeasurementFault& m : d.measurement) {
      r << "- " << m.kind << (m.channel.empty() ? "" : " of " + m.channel) << ": "
        << (m.kind == "pose_delay" ? Fixed(m.estimate * 1e3, 2) + " ms (the pose lags the command)"
                                   : "factor " + Fixed(m.estimate, 4) + " (the channel reads this times the truth)")
        << ", delta BIC " << Fixed(m.delta_bic, 1) << "\n";
    }
  }
  const Discovery& disc = d.discovery;
  r << "\n## Discovery in the force residual\n\n";
  if (disc.terms.empty()) {
    r << "Nothing found: " << disc.why_not << ".\n";
  } else {
    if (disc.rows == 0) {
      r << (data.robot ? "The bed's force on the foot is neither recorded (no foot wrench) nor measured by an IMU: "
                         "it shows only through the motion. "
                       : "No stretch of the plate's motion was long and fast enough to estimate the bed's force "
                         "from: it shows only through the motion. ");
    } else {
      r << (data.robot ? "The bed's force residual on the foot (normal and tangential), from "
                       : "The bed's force residual along the axis, from ")
        << disc.force_source << ": " << FormatShort(disc.residual_rms_N, 3) << " N RMS over " << disc.rows
        << (data.robot ? " samples" : " test functions") << " (noise " << FormatShort(disc.sigma_N, 3) << " N). ";
    }
    r << "Regressed in the recorded channels, beyond what the existing parameters can do (NRMSE "
      << FormatShort(disc.residual_nrmse, 3) << "), the candidate **" << disc.name << "**, `" << disc.formula
      << "`, explains " << FormatShort(disc.explained_nrmse, 3) << " of it.\n\n"
      << "| library column | inclusion probability (bagged over trials) |\n|---|---|\n";
    std::vector<std::pair<double, std::string>> sorted;
    for (const auto& [label, p] : disc.inclusion) sorted.push_back({-p, label});
    std::sort(sorted.begin(), sorted.end());
    for (std::size_t i = 0; i < sorted.size() && i < 10; ++i)
      r << "| " << sorted[i].second << " | " << Fixed(-sorted[i].first, 2) << " |\n";
  }
  r << "\n## Recalibrated parameters (existing ones, no new term)\n\n| parameter | value |\n|---|---|\n";
  for (const auto& [k, v] : d.recalibrated) r << "| " << k << " | " << core::FormatShort(v) << " |\n";
  r << "\n## Candidate terms (first round, fitted with the existing parameters)\n\n"
       "| term | delta BIC | NRMSE | parameters |\n|---|---|---|---|\n";
  for (const TermFit& f : d.candidates) {
    r << "| " << f.term << " | " << Fixed(f.delta_bic, 1) << " | " << Sci(f.nrmse) << " | "
      << Join(f.parameters, [](const auto& kv) { return kv.first + " = " + FormatShort(kv.second); })
      << (f.failure.empty() ? "" : " (fit failed: " + f.failure + ")") << " |\n";
  }
  if (!d.missing_physics.empty()) {
    r << "\n## Missing physics\n\n| term | parameter | value | 95 % interval (bootstrap over trials) | delta BIC |\n"
         "|---|---|---|---|---|\n";
    for (const MissingTerm& t : d.missing_physics) {
      for (const auto& [k, v] : t.parameters) {
        const auto ci = t.ci95.find(k);
        r << "| " << t.term << " | " << k << " | " << FormatShort(v) << " | "
          << (ci == t.ci95.end() ? "n/a"
                                 : "[" + FormatShort(ci->second.first) + ", " + FormatShort(ci->second.second) + "]")
          << " | " << Fixed(t.delta_bic, 1) << " |\n";
      }
    }
    for (const MissingTerm& t : d.missing_physics) {
      if (!t.formula.empty()) r << "\n`" << t.term << "` (discovered): `" << t.formula << "`\n";
      r << "\nHeld-out NRMSE gain of `" << t.term << "`: " << Sci(t.heldout_gain) << " (bootstrap spread "
        << Sci(t.heldout_gain_spread) << ").\n";
    }
    r << "\n![the term against the data](term.png)\n";
  }
  if (d.verdict == "confounded") {
    const SeparatingTrial& s = d.separating_trial;
    r << "\n## Confounded\n\n"
      << Join(d.confounded_with, [](const std::string& t) { return "`" + t + "`"; })
      << " explain these trials equally well. ";
    if (data.robot) {
      r << "A hop at " << Fixed(s.angle_deg, 0) << " deg";
      if (s.f_max_N > 0.0) r << " (a " << Fixed(s.f_max_N, 0) << " N drive over " << Fixed(s.t_end_s, 3) << " s)";
      if (s.command_N != 0.0)
        r << " with a leg command of " << Fixed(s.command_N, 0) << " N from " << Fixed(s.command_start_s * 1e3, 1)
          << " to " << Fixed(s.command_end_s * 1e3, 1) << " ms after the release";
      r << " would separate them: their fitted models differ there by " << Fixed(s.depth_difference_m * 1e3, 2)
        << " mm RMS in the body's x and " << Fixed(s.slip_difference_m * 1e3, 2) << " mm in its height";
    } else {
      r << "A trial at " << Fixed(s.angle_deg, 0) << " deg with a " << Fixed(s.f_max_N, 0) << " N half-sine drive over "
        << Fixed(s.t_end_s, 3) << " s would separate them: their fitted models differ there by "
        << Fixed(s.depth_difference_m * 1e3, 2) << " mm RMS in depth and " << Fixed(s.slip_difference_m * 1e3, 2)
        << " mm in slip";
    }
    r << (s.noise_ratio > 0.0 ? " (" + Fixed(s.noise_ratio, 1) + " times the noise)" : "") << ".\n";
  }
  r << "\n## How the verdict was reached\n\n";
  for (const std::string& line : d.reasoning) r << "- " << line << "\n";
  return r.str();
}

void WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  f.close();
  if (!f) throw std::runtime_error("cannot write '" + path + "'");
}

void CheckOutputDirectory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create output directory '" + dir + "': " + ec.message());
  const std::string probe = dir + "/.hop_diagnose_write_test";
  {
    std::ofstream out(probe);
    out << "probe\n";
    if (!out.good()) throw std::runtime_error("cannot write in output directory '" + dir + "'");
  }
  std::filesystem::remove(probe, ec);
}

void WriteDiagnosis(const std::string& dir, const Diagnosis& d, const Dataset& data) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create output directory '" + dir + "': " + ec.message());
  WriteTextFile(dir + "/diagnosis.json", DiagnosisJson(d, data));
  WriteTextFile(dir + "/report.md", DiagnosisReport(d, data));
  // The models as configs the simulator runs (hop.launch config:=DIR/augmented.yaml).
  WriteTextFile(dir + "/recalibrated.yaml", "# hop_diagnose: the model's existing parameters re-fitted to " +
                                                std::to_string(data.size()) + " recorded trial(s)\n" +
                                                core::EmitYaml(d.recalibrated_model.ToYaml()) + "\n");
  WriteTextFile(dir + "/augmented.yaml", "# hop_diagnose: the final model (verdict " + d.verdict +
                                             "), with the terms found\n" + core::EmitYaml(d.final_model.ToYaml()) +
                                             "\n");
  for (std::size_t k = 0; k < data.size(); ++k) {
    const TrialData& t = data.trials[k];
    const AlignedTrial& a = t.aligned;
    std::vector<Resimulation> sims{Resimulate(t, d.baseline_model), Resimulate(t, d.recalibrated_model),
                                   Resimulate(t, d.final_model)};
    sims.push_back(k < d.heldout_recalibrated.size() ? Resimulate(t, d.heldout_recalibrated[k]) : sims[1]);
    sims.push_back(k < d.heldout_final.size() ? Resimulate(t, d.heldout_final[k]) : sims[2]);
    const auto& rec = t.channels;
    std::vector<std::vector<std::vector<double>>> sim;
    for (const Resimulation& s : sims) sim.push_back(s.channels);
    std::ostringstream csv;
    csv << "# " << a.source << ", angle_deg " << Fixed(AngleDeg(t), 2) << "\nt,phase";
    std::vector<std::string> names;
    for (std::size_t id : t.ids) names.push_back(data.table()[id].name);
    for (const std::string& n : names) {
      for (const char* what :
           {"recorded", "baseline", "recalibrated", "final", "heldout_recalibrated", "heldout_final"})
        csv << "," << n << "_" << what;
    }
    csv << "\n";
    for (std::size_t i = 0; i < a.t_s.size(); ++i) {
      csv << core::FormatNumber(a.t_s[i]) << "," << PhaseName(sims[2].phase[i]);
      for (std::size_t c = 0; c < names.size(); ++c) {
        // What the recording has at this slot (nan where it has no sample), and each model at the sample's stamp.
        csv << "," << (t.present[c][i] ? core::FormatNumber(rec[c][i]) : std::string("nan"));
        for (const auto& s : sim) csv << "," << core::FormatNumber(ModelAtSample(t, c, s[c], i));
      }
      csv << "\n";
    }
    WriteTextFile(dir + "/series_" + std::to_string(k) + ".csv", csv.str());
  }
}

}  // namespace granular_hopper::diagnosis
