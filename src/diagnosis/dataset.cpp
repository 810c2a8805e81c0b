#include "granular_hopper/diagnosis/dataset.h"

#include <algorithm>
#include <cmath>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/diagnosis/compare.h"
#include "granular_hopper/diagnosis/recalibrate.h"

namespace granular_hopper::diagnosis {

const char* PhaseName(Phase phase) {
  switch (phase) {
    case Phase::kIdle:
      return "idle";
    case Phase::kLoading:
      return "loading";
    case Phase::kUnloading:
      return "unloading";
    case Phase::kRebound:
      return "rebound";
    case Phase::kRest:
      return "rest";
    case Phase::kStance:
      return "stance";
    case Phase::kTakeoff:
      return "takeoff";
    case Phase::kFlight:
      return "flight";
    case Phase::kLanding:
      return "landing";
  }
  return "unknown";
}

Phase PhaseOf(core::HopPhase p) {
  switch (p) {
    case core::HopPhase::kIdle:
      return Phase::kIdle;
    case core::HopPhase::kLoading:
      return Phase::kLoading;
    case core::HopPhase::kUnloading:
      return Phase::kUnloading;
    case core::HopPhase::kRebound:
      return Phase::kRebound;
    case core::HopPhase::kRest:
      return Phase::kRest;
  }
  return Phase::kIdle;
}

const std::vector<ChannelSpec>& ChannelTable(bool robot) {
  static const std::vector<ChannelSpec> plate{
      {"depth", "m", true}, {"slip", "m", true}, {"terrain_normal", "N", false}, {"terrain_tangential", "N", false}};
  static const std::vector<ChannelSpec> hop{{"body_x", "m", true},
                                            {"body_z", "m", true},
                                            {"body_pitch", "rad", true},
                                            {"foot_slip", "m", true},
                                            {"foot_sinkage", "m", true},
                                            {"foot_normal", "N", false},
                                            {"foot_tangential", "N", false},
                                            {"foot_moment", "N m", false},
                                            {"imu_accel_x", "m/s^2", false},
                                            {"imu_accel_z", "m/s^2", false},
                                            {"imu_pitch_rate", "rad/s", false},
                                            {"leg_joint", "rad", false}};
  return robot ? hop : plate;
}

namespace {

// Where each channel comes from: one row per channel of ChannelTable, the recorded stream, its component, a sign, and
// for x channels the standing position it counts from. Both the recording's channels and a model's read it.
enum class Source : std::uint8_t { kPosition, kTerrain, kBody, kFoot, kWrench, kImu, kJoint };
enum class Origin : std::uint8_t { kNone, kBodyX0, kFootX0 };
struct ChannelSource {
  std::size_t row;
  Source stream;
  int component;
  double sign;
  Origin origin;
};
const std::vector<ChannelSource>& SourceTable(bool robot) {
  static const std::vector<ChannelSource> plate{{0, Source::kPosition, 2, -1.0, Origin::kNone},
                                                {1, Source::kPosition, 0, 1.0, Origin::kNone},
                                                {2, Source::kTerrain, 2, 1.0, Origin::kNone},
                                                {3, Source::kTerrain, 0, 1.0, Origin::kNone}};
  static const std::vector<ChannelSource> hop{
      {0, Source::kBody, 0, 1.0, Origin::kBodyX0}, {1, Source::kBody, 1, 1.0, Origin::kNone},
      {2, Source::kBody, 2, 1.0, Origin::kNone},   {3, Source::kFoot, 0, 1.0, Origin::kFootX0},
      {4, Source::kFoot, 1, -1.0, Origin::kNone},  {5, Source::kWrench, 1, 1.0, Origin::kNone},
      {6, Source::kWrench, 0, 1.0, Origin::kNone}, {7, Source::kWrench, 2, 1.0, Origin::kNone},
      {8, Source::kImu, 0, 1.0, Origin::kNone},    {9, Source::kImu, 1, 1.0, Origin::kNone},
      {10, Source::kImu, 2, 1.0, Origin::kNone},   {11, Source::kJoint, 0, 1.0, Origin::kNone}};
  return robot ? hop : plate;
}

double OriginOf(const ChannelSource& s, const AlignedHop* h) {
  if (!h || s.origin == Origin::kNone) return 0.0;
  return s.origin == Origin::kBodyX0 ? h->body_x0_m : h->foot_x0_m;
}

// A hop's dense series of one stream (the model's, or the recording's resampled), or null if it has none.
const std::vector<Eigen::Vector3d>* DenseOf(const AlignedHop& h, Source s) {
  switch (s) {
    case Source::kBody:
      return h.body_recorded ? &h.body : nullptr;
    case Source::kFoot:
      return h.foot ? &*h.foot : nullptr;
    case Source::kWrench:
      return h.foot_wrench ? &*h.foot_wrench : nullptr;
    case Source::kImu:
      return h.imu ? &*h.imu : nullptr;
    default:
      return nullptr;
  }
}

bool HasStream(const AlignedHop& h, Source s) {
  return s == Source::kJoint ? h.leg_joint.has_value() : DenseOf(h, s) != nullptr;
}

}  // namespace

std::vector<std::size_t> HopChannelIds(const AlignedHop& h) {
  std::vector<std::size_t> ids;
  for (const ChannelSource& s : SourceTable(true)) {
    if (HasStream(h, s.stream)) ids.push_back(s.row);
  }
  return ids;
}

std::vector<std::vector<double>> HopChannels(const AlignedHop& h) {
  std::vector<std::vector<double>> c;
  for (const ChannelSource& s : SourceTable(true)) {
    if (!HasStream(h, s.stream)) continue;
    std::vector<double>& x = c.emplace_back();
    x.reserve(h.body.size());
    const double origin = OriginOf(s, &h);
    if (s.stream == Source::kJoint) {
      for (double q : *h.leg_joint) x.push_back(s.sign * q - origin);
    } else {
      for (const Eigen::Vector3d& v : *DenseOf(h, s.stream)) x.push_back(s.sign * v[s.component] - origin);
    }
  }
  return c;
}

// The take-off window: this much either side of the take-off [s].
constexpr double kTakeoffHalfS = 0.005;

std::vector<Phase> HopPhases(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& body) {
  const std::size_t n = t.size();
  std::vector<Phase> phase(n, Phase::kStance);
  const std::size_t takeoff = TakeoffIndex(t, body);
  if (takeoff == 0) return phase;
  std::size_t apex = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (body[i].y() > body[apex].y()) apex = i;
  }
  // Landing only when the grid reaches past the highest point (the whole flight kept).
  const bool has_apex = apex + 1 < n;
  for (std::size_t i = 0; i < n; ++i) {
    const double since = t[i] - t[takeoff];
    phase[i] = since < -kTakeoffHalfS   ? Phase::kStance
               : since <= kTakeoffHalfS ? Phase::kTakeoff
               : !has_apex || i <= apex ? Phase::kFlight
                                        : Phase::kLanding;
  }
  return phase;
}

std::vector<std::string> ChannelNames(bool with_terrain) {
  std::vector<std::string> names{"depth", "slip"};
  if (with_terrain) names.insert(names.end(), {"terrain_normal", "terrain_tangential"});
  return names;
}

std::vector<std::vector<double>> Channels(const std::vector<Eigen::Vector3d>& position_m,
                                          const std::vector<Eigen::Vector3d>* terrain_N) {
  std::vector<std::vector<double>> c;
  for (const ChannelSource& s : SourceTable(false)) {
    const std::vector<Eigen::Vector3d>* v = s.stream == Source::kPosition ? &position_m : terrain_N;
    if (!v) continue;
    std::vector<double>& x = c.emplace_back();
    x.reserve(v->size());
    for (const Eigen::Vector3d& p : *v) x.push_back(s.sign * p[s.component]);
  }
  return c;
}

NoiseModel WhiteNoise(double sigma, NoiseModel::Source source) {
  NoiseModel m;
  m.source = source;
  m.sigma = m.innovation_sigma = sigma;
  m.phi = {{}};
  m.gain = {1.0};
  return m;
}

NoiseModel FitNoiseModel(const std::vector<std::vector<double>>& runs, int max_order) {
  // Burg's method over every run at once (each run less its mean: the robot stands at another place before each hop):
  // its reflection coefficients pool the forward and backward prediction errors of all runs, stay inside (-1, 1), and
  // are far less biased than Yule-Walker's on runs of ~100 samples of a strongly correlated noise.
  const auto P = static_cast<std::size_t>(std::max(0, max_order));
  std::vector<std::vector<double>> f, b;
  double ss = 0.0;
  std::size_t n_total = 0, n_runs = 0;
  for (const std::vector<double>& run : runs) {
    if (run.size() < 4) continue;
    double mean = 0.0;
    for (double x : run) mean += x / static_cast<double>(run.size());
    std::vector<double>& x = f.emplace_back(run.size());
    for (std::size_t i = 0; i < run.size(); ++i) x[i] = run[i] - mean, ss += x[i] * x[i];
    b.push_back(x);
    n_total += run.size();
    ++n_runs;
  }
  if (n_total <= n_runs || !(ss > 0.0)) {
    NoiseModel m = WhiteNoise(0.0, NoiseModel::Source::kRest);
    m.samples = n_total;
    return m;
  }
  // Each order's prediction error power, measured on the errors themselves: a noise correlated over many samples has
  // a run mean far from zero, which takes noise power with it, but its innovations barely feel it. Order 0's is
  // normalised as the others are, so that BIC compares like with like.
  std::vector<std::vector<double>> phi{{}};
  std::vector<double> v{ss / static_cast<double>(n_total)}, reflection;
  // An order needs ten samples per coefficient to be tried at all.
  for (std::size_t m = 1; m <= P && 10 * (m + 1) <= n_total; ++m) {
    // Errors of order m-1: forward f[i] for i >= m-1, backward b[i]; the pair (f[i], b[i-1]) for i >= m.
    double num = 0.0, den = 0.0;
    for (std::size_t r = 0; r < f.size(); ++r) {
      for (std::size_t i = m; i < f[r].size(); ++i) {
        num += f[r][i] * b[r][i - 1];
        den += f[r][i] * f[r][i] + b[r][i - 1] * b[r][i - 1];
      }
    }
    if (!(den > 0.0)) break;
    const double k = 2.0 * num / den;
    if (!(std::abs(k) < 1.0)) break;
    for (std::size_t r = 0; r < f.size(); ++r) {
      for (std::size_t i = f[r].size(); i-- > m;) {
        const double fi = f[r][i], bi = b[r][i - 1];
        f[r][i] = fi - k * bi;
        b[r][i] = bi - k * fi;
      }
    }
    double power = 0.0, count = 0.0;
    for (std::size_t r = 0; r < f.size(); ++r) {
      for (std::size_t i = m; i < f[r].size(); ++i) power += f[r][i] * f[r][i] + b[r][i] * b[r][i], count += 2.0;
    }
    if (!(power > 0.0)) break;
    const std::vector<double>& prev = phi.back();
    std::vector<double> next(m);
    for (std::size_t j = 1; j < m; ++j) next[j - 1] = prev[j - 1] - k * prev[m - j - 1];
    next[m - 1] = k;
    phi.push_back(std::move(next));
    v.push_back(power / count);
    reflection.push_back(k);
  }
  const double N = static_cast<double>(n_total);
  std::size_t best = 0;
  for (std::size_t p = 1; p < v.size(); ++p) {
    if (N * std::log(v[p]) + static_cast<double>(p) * std::log(N) <
        N * std::log(v[best]) + static_cast<double>(best) * std::log(N))
      best = p;
  }
  NoiseModel m;
  m.source = NoiseModel::Source::kRest;
  m.samples = n_total;
  // The model's own marginal variance and the gains that scale each predictor's innovation to it: a product of the
  // reflection coefficients, so that whitened noise has the marginal sigma whatever the start of its run.
  double shrink = 1.0;
  m.phi.push_back({});
  m.gain.push_back(1.0);
  for (std::size_t q = 1; q <= best; ++q) {
    shrink *= 1.0 - reflection[q - 1] * reflection[q - 1];
    m.phi.push_back(phi[q]);
    m.gain.push_back(1.0 / std::sqrt(shrink));
  }
  // A white noise's sigma less the degree of freedom each run's mean took.
  const double power = best == 0 ? ss / static_cast<double>(n_total - n_runs) : v[best];
  m.innovation_sigma = std::sqrt(power);
  m.sigma = std::sqrt(power / shrink);
  m.ar = phi[best];
  if (!m.white()) {
    // The rest through the filter: the autocorrelation a residual of pure noise would show.
    std::vector<double> c(kReferenceLags + 1, 0.0);
    for (const std::vector<double>& run : runs) {
      if (run.size() < 4) continue;
      double mean = 0.0;
      for (double x : run) mean += x / static_cast<double>(run.size());
      std::vector<double> x(run.size()), w(run.size());
      for (std::size_t i = 0; i < run.size(); ++i) x[i] = run[i] - mean;
      Whiten(m, x.data(), x.size(), w.data());
      for (std::size_t k = 0; k <= kReferenceLags; ++k) {
        for (std::size_t i = k; i < w.size(); ++i) c[k] += w[i] * w[i - k];
      }
    }
    for (std::size_t k = 1; k <= kReferenceLags; ++k) m.reference_acf.push_back(c[0] > 0.0 ? c[k] / c[0] : 0.0);
    m.reference_samples = static_cast<double>(n_total);
  }
  return m;
}

void Whiten(const NoiseModel& noise, const double* x, std::size_t n, double* out) {
  if (noise.white()) {
    std::copy(x, x + n, out);
    return;
  }
  const std::size_t p = noise.ar.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t q = std::min(i, p);
    const std::vector<double>& a = noise.phi[q];
    double e = x[i];
    for (std::size_t j = 1; j <= q; ++j) e -= a[j - 1] * x[i - j];
    out[i] = noise.gain[q] * e;
  }
}

namespace {

const StreamView* ViewOf(const AlignedTrial& a, Source s) {
  const std::optional<StreamView>* v = nullptr;
  if (a.hop) {
    const AlignedHop& h = *a.hop;
    v = s == Source::kBody     ? &h.body_view
        : s == Source::kFoot   ? &h.foot_view
        : s == Source::kWrench ? &h.wrench_view
        : s == Source::kImu    ? &h.imu_view
        : s == Source::kJoint  ? &h.joint_view
                               : nullptr;
  } else {
    v = s == Source::kPosition ? &a.position_view : s == Source::kTerrain ? &a.terrain_view : nullptr;
  }
  return v && *v ? &**v : nullptr;
}

// The channels as recorded, slot by slot (TrialData's channels, present, offsets, runs, coverage and rest), from each
// stream's view; a trial built without views (every slot a sample on the grid) keeps its dense channels.
void FillRecorded(TrialData& t) {
  const AlignedTrial& a = t.aligned;
  const std::size_t n = a.t_s.size();
  const AlignedHop* h = a.hop ? &*a.hop : nullptr;
  for (std::size_t c = 0; c < t.ids.size(); ++c) {
    const ChannelSource& src = SourceTable(t.is_hop())[t.ids[c]];
    const StreamView* view = ViewOf(a, src.stream);
    std::vector<std::uint8_t>& present = t.present.emplace_back(n, 1);
    std::vector<double>& offset = t.offset_s.emplace_back(n, 0.0);
    ChannelCoverage& cover = t.coverage.emplace_back();
    cover.slots = n;
    std::vector<std::vector<double>>& rest = t.rest.emplace_back();
    if (view && view->slots() == n) {
      const double origin = OriginOf(src, h);
      for (std::size_t i = 0; i < n; ++i) {
        present[i] = view->present[i];
        offset[i] = view->offset_s[i];
        t.channels[c][i] = present[i] ? src.sign * view->v[i][src.component] - origin : 0.0;
      }
      for (const auto& run : view->rest) {
        std::vector<double>& r = rest.emplace_back();
        for (const Eigen::Vector3d& v : run) r.push_back(src.sign * v[src.component] - origin);
      }
      cover.topic = view->topic;
      cover.recorded = view->recorded;
      cover.unslotted = view->unslotted;
      cover.outliers = view->outliers;
      cover.spacing_s = view->spacing_s;
      cover.gaps = view->gaps;
    }
    // Runs: consecutive samples, broken where two are further apart than kGapSpacings of the stream's spacings.
    std::vector<std::size_t>& starts = t.run_start.emplace_back();
    const double gap = kGapSpacings * (cover.spacing_s > 0.0 ? cover.spacing_s : (n > 1 ? a.t_s[1] - a.t_s[0] : 1.0));
    double last = -HUGE_VAL;
    std::size_t count = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!present[i]) continue;
      const double stamp = a.t_s[i] + offset[i];
      if (starts.empty() || stamp - last > gap + 1e-12) starts.push_back(i);
      last = stamp;
      ++count;
    }
    t.observed.push_back(count);
    if (!view) cover.recorded = count;  // a trial built without views: every slot a sample
    const double span = n > 1 ? a.t_s.back() - a.t_s.front() : 0.0;
    cover.expected = cover.spacing_s > 0.0 ? static_cast<std::size_t>(std::floor(span / cover.spacing_s + 0.5)) + 1 : n;
  }
}

// The recorded samples of channel c, run by run.
std::vector<std::vector<double>> Runs(const TrialData& t, std::size_t c) {
  std::vector<std::vector<double>> runs;
  const std::vector<std::size_t>& starts = t.run_start[c];
  for (std::size_t r = 0; r < starts.size(); ++r) {
    const std::size_t end = r + 1 < starts.size() ? starts[r + 1] : t.samples();
    std::vector<double>& x = runs.emplace_back();
    for (std::size_t i = starts[r]; i < end; ++i) {
      if (t.present[c][i]) x.push_back(t.channels[c][i]);
    }
  }
  return runs;
}

// White noise from the trial's own samples: third differences within runs (never across a gap).
double HighFrequencyNoise(const TrialData& t, std::size_t c) { return EstimateNoise(Runs(t, c)); }

TrialData MakeHopData(const AlignedTrial& a) {
  TrialData t;
  t.aligned = a;
  const AlignedHop& h = *a.hop;
  t.angle_rad = h.kickoff.angle_rad;
  t.ids = HopChannelIds(h);
  t.channels = HopChannels(h);
  FillRecorded(t);
  for (std::size_t c = 0; c < t.channels.size(); ++c) t.noise.push_back(HighFrequencyNoise(t, c));
  t.phase = HopPhases(a.t_s, h.body);
  // A force-profile kick-off's peak and end, for designs scaled like it (a spring release has neither).
  if (h.kickoff.profile && h.kickoff.drive != HopKickoff::Drive::kSpring) {
    for (double s : a.t_s) {
      const double f = h.kickoff.profile->Force(s);
      t.peak_force_N = std::max(t.peak_force_N, f);
      if (f > 0.0) t.drive_end_s = s;
    }
  }
  return t;
}

TrialData MakeTrialData(const AlignedTrial& a) {
  if (a.hop) return MakeHopData(a);
  TrialData t;
  t.aligned = a;
  t.angle_rad = DriveAngle(a);
  t.channels = Channels(a.position_m, a.terrain_N ? &*a.terrain_N : nullptr);
  for (std::size_t c = 0; c < t.channels.size(); ++c) t.ids.push_back(c);
  FillRecorded(t);
  for (std::size_t c = 0; c < t.channels.size(); ++c) t.noise.push_back(HighFrequencyNoise(t, c));
  std::size_t peak = 0;
  for (std::size_t i = 0; i < a.t_s.size(); ++i) {
    const double f = a.command_N[i].norm();
    if (f > a.command_N[peak].norm()) peak = i;
    if (f > 0.0) t.drive_end_s = a.t_s[i];
  }
  t.peak_force_N = a.command_N[peak].norm();
  // The recording's own phases, so that the cells of a residual test are the same whatever model is compared.
  for (std::size_t i = 0; i < a.t_s.size(); ++i) {
    t.phase.push_back(i < peak                            ? Phase::kLoading
                      : a.t_s[i] <= t.drive_end_s + 1e-12 ? Phase::kUnloading
                                                          : Phase::kRest);
  }
  return t;
}

// Per channel, the noise model: from the rest the trials recorded when there is enough of it (one model for the
// channel: one rig), else white from each trial's own high frequencies. Then the pooled noise per channel, scaled,
// and the level over every residual.
void SetNoise(Dataset& d) {
  const std::size_t rows = d.table().size();
  d.noise_model.assign(rows, WhiteNoise(0.0, NoiseModel::Source::kHighFrequency));
  for (std::size_t row = 0; row < rows; ++row) {
    std::vector<std::vector<double>> runs;
    std::size_t samples = 0;
    bool recorded = false;
    for (const TrialData& t : d.trials) {
      for (std::size_t c = 0; c < t.ids.size(); ++c) {
        if (t.ids[c] != row) continue;
        recorded = true;
        for (const auto& run : t.rest[c]) runs.push_back(run), samples += run.size();
      }
    }
    if (!recorded) continue;
    // The trials' own high-frequency sigma, pooled: the white estimate, and a check on the rest's.
    double hf_ss = 0.0, hf_n = 0.0;
    for (const TrialData& t : d.trials) {
      for (std::size_t c = 0; c < t.ids.size(); ++c) {
        if (t.ids[c] != row) continue;
        hf_ss += t.noise[c] * t.noise[c] * static_cast<double>(t.observed[c]);
        hf_n += static_cast<double>(t.observed[c]);
      }
    }
    const double hf_sigma = hf_n > 0.0 ? std::sqrt(hf_ss / hf_n) : 0.0;
    NoiseModel m;
    if (samples >= kMinRestSamples) m = FitNoiseModel(runs);
    // A rest far quieter than the trial's own high frequencies is not the trial's noise (a logger that holds its last
    // value, a simulator that writes the state it starts from): a low-pass noise has more power than its high
    // frequencies show, and only a noise near alternating sign from sample to sample has much less.
    if (samples >= kMinRestSamples && !(m.sigma < 0.5 * hf_sigma)) {
      // Below the resolution a re-simulation reproduces a recording to, a noise has no colour worth whitening.
      if (m.sigma <= kResolution / d.scale[row]) {
        const std::size_t n = m.samples;
        m = WhiteNoise(m.sigma, NoiseModel::Source::kRest);
        m.samples = n;
      }
      d.noise_model[row] = m;
      for (TrialData& t : d.trials) {
        for (std::size_t c = 0; c < t.ids.size(); ++c) {
          if (t.ids[c] == row) t.noise[c] = m.sigma;
        }
      }
    } else {
      // Reported as the pooled sigma of the trials' own estimates.
      d.noise_model[row] = WhiteNoise(hf_sigma, NoiseModel::Source::kHighFrequency);
      d.noise_model[row].samples = static_cast<std::size_t>(hf_n);
    }
  }
  std::vector<double> sum(rows, 0.0), count(rows, 0.0);
  double all = 0.0, all_count = 0.0;
  for (const TrialData& t : d.trials) {
    for (std::size_t c = 0; c < t.channels.size(); ++c) {
      const std::size_t id = t.ids[c];
      const double s = t.noise[c] * d.scale[id];
      const double n = static_cast<double>(t.observed[c]);
      sum[id] += s * s * n;
      count[id] += n;
    }
  }
  d.noise_nrmse.clear();
  d.channels.clear();
  for (std::size_t c = 0; c < rows; ++c) {
    if (count[c] > 0.0) {
      d.noise_nrmse.push_back(std::sqrt(sum[c] / count[c]));
      d.channels.push_back(d.table()[c].name);
      all += sum[c];
      all_count += count[c];
    }
  }
  d.noise_total = all_count > 0.0 ? std::sqrt(all / all_count) : 0.0;
}

}  // namespace

std::size_t Dataset::ResidualCount() const {
  std::size_t n = 0;
  for (const TrialData& t : trials) {
    for (std::size_t c : t.observed) n += c;
  }
  return n;
}

std::vector<double> Dataset::Information() const {
  std::vector<double> out;
  for (const NoiseModel& m : noise_model) {
    double tau = 1.0;
    for (double r : m.reference_acf) tau += 2.0 * r;
    out.push_back(1.0 / std::max(1.0, tau));
  }
  return out;
}

Dataset Dataset::Subset(const std::vector<std::size_t>& indices) const {
  Dataset d;
  d.robot = robot;
  d.scale = scale;
  d.noise_nrmse = noise_nrmse;
  d.noise_model = noise_model;
  d.channels = channels;
  d.noise_total = noise_total;
  for (std::size_t k : indices) d.trials.push_back(trials.at(k));
  return d;
}

Dataset Dataset::Without(std::size_t k) const {
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < trials.size(); ++i) {
    if (i != k) keep.push_back(i);
  }
  return Subset(keep);
}

Dataset MakeDataset(const std::vector<AlignedTrial>& trials) {
  if (trials.empty()) throw core::InvalidArgument("the diagnosis needs at least one recorded trial");
  Dataset d;
  d.robot = trials.front().hop.has_value();
  std::vector<double> range(d.table().size(), 0.0);
  for (const AlignedTrial& a : trials) {
    if (a.hop.has_value() != d.robot)
      throw core::InvalidArgument("'" + a.source + "' is a " + (a.hop ? "hop" : "plate trial") + " but '" +
                                  trials.front().source + "' is a " + (d.robot ? "hop" : "plate trial") +
                                  ": one diagnosis takes recordings of one kind");
    d.trials.push_back(MakeTrialData(a));
    const TrialData& t = d.trials.back();
    for (std::size_t c = 0; c < t.channels.size(); ++c)
      range[t.ids[c]] = std::max(range[t.ids[c]], RecordedRange(t, c));
  }
  // One scale per channel over every trial, not per trial: a channel that barely moves in one trial (slip at 90 deg)
  // would otherwise be noise magnified to order one.
  for (double r : range) d.scale.push_back(r > 0.0 ? 1.0 / r : 1.0);
  SetNoise(d);
  return d;
}

double CatmullRom(const std::vector<double>& v, double x) {
  const double last = static_cast<double>(v.size() - 1);
  if (x <= 0.0) return v.front();
  if (x >= last) return v.back();
  const auto i = static_cast<std::ptrdiff_t>(std::floor(x));
  const double t = x - static_cast<double>(i);
  auto p = [&](std::ptrdiff_t j) {
    return v[static_cast<std::size_t>(std::clamp<std::ptrdiff_t>(j, 0, static_cast<std::ptrdiff_t>(v.size()) - 1))];
  };
  const double p0 = p(i - 1), p1 = p(i), p2 = p(i + 1), p3 = p(i + 2);
  return 0.5 * ((2.0 * p1) + (-p0 + p2) * t + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t * t +
                (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * t * t * t);
}

namespace {

// Runs the whitening filter over channel c's samples of x (per slot), run by run, in place.
void WhitenRuns(const NoiseModel& noise, const TrialData& t, std::size_t c, double* x) {
  if (noise.white()) return;
  const std::vector<std::size_t>& starts = t.run_start[c];
  std::vector<double> in, out;
  std::vector<std::size_t> slot;
  for (std::size_t r = 0; r < starts.size(); ++r) {
    const std::size_t end = r + 1 < starts.size() ? starts[r + 1] : t.samples();
    in.clear(), slot.clear();
    for (std::size_t i = starts[r]; i < end; ++i) {
      if (t.present[c][i]) in.push_back(x[i]), slot.push_back(i);
    }
    out.resize(in.size());
    Whiten(noise, in.data(), in.size(), out.data());
    for (std::size_t j = 0; j < slot.size(); ++j) x[slot[j]] = out[j];
  }
}

}  // namespace

double ModelAtSample(const TrialData& t, std::size_t c, const std::vector<double>& series, std::size_t i) {
  const double off = t.offset_s[c][i];
  if (off == 0.0 || t.samples() < 2) return series[i];
  const double dt = t.aligned.t_s[1] - t.aligned.t_s[0];
  return CatmullRom(series, static_cast<double>(i) + off / dt);
}

double RecordedRange(const TrialData& t, std::size_t c) {
  double lo = HUGE_VAL, hi = -HUGE_VAL;
  for (std::size_t i = 0; i < t.samples(); ++i) {
    if (t.present[c][i]) lo = std::min(lo, t.channels[c][i]), hi = std::max(hi, t.channels[c][i]);
  }
  return hi > lo ? hi - lo : 0.0;
}

void RawResidual(const TrialData& t, std::size_t c, const std::vector<double>& series, double* out) {
  const std::vector<double>& y = t.channels[c];
  const std::vector<std::uint8_t>& present = t.present[c];
  for (std::size_t i = 0; i < t.samples(); ++i) out[i] = present[i] ? y[i] - ModelAtSample(t, c, series, i) : 0.0;
}

void WhitenedResidual(const Dataset& d, const TrialData& t, std::size_t c, const std::vector<double>& series,
                      double* out) {
  const double scale = d.scale[t.ids[c]];
  const std::vector<double>& y = t.channels[c];
  const std::vector<std::uint8_t>& present = t.present[c];
  for (std::size_t i = 0; i < t.samples(); ++i)
    out[i] = present[i] ? scale * (y[i] - ModelAtSample(t, c, series, i)) : 0.0;
  WhitenRuns(d.noise_model[t.ids[c]], t, c, out);
}

void WhitenedModel(const Dataset& d, const TrialData& t, std::size_t c, const std::vector<double>& series,
                   double* out) {
  const double scale = d.scale[t.ids[c]];
  for (std::size_t i = 0; i < t.samples(); ++i) out[i] = t.present[c][i] ? scale * ModelAtSample(t, c, series, i) : 0.0;
  WhitenRuns(d.noise_model[t.ids[c]], t, c, out);
}

void WhitenedRecording(const Dataset& d, const TrialData& t, std::size_t c, double* out) {
  const double scale = d.scale[t.ids[c]];
  for (std::size_t i = 0; i < t.samples(); ++i) out[i] = t.present[c][i] ? scale * t.channels[c][i] : 0.0;
  WhitenRuns(d.noise_model[t.ids[c]], t, c, out);
}

}  // namespace granular_hopper::diagnosis
