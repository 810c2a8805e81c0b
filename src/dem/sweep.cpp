#include "granular_hopper/dem/sweep.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <optional>

#include "granular_hopper/core/binary_io.h"
#include "granular_hopper/core/checkpoint_file.h"
#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/core/stop.h"

namespace granular_hopper::dem {

using core::FormatNumber;

namespace {

FieldSlice TakeSlice(const DemPlate& plate, double t_s) {
  FieldSlice s;
  s.t_s = t_s;
  s.plate = plate.State();
  const Particles& p = plate.world().particles();
  const Plate& pl = plate.world().plate();
  for (std::size_t i = 0; i < p.size(); ++i) {
    // The band of grains across the plate's width, as the paper's cut through the middle.
    if (std::abs(p.x[i].y() - pl.center.y()) > pl.half_extents.y()) continue;
    const NormalizedVelocity n = NormalizeVelocity(p.v[i], pl.velocity, plate.Grains().v_norm_floor_mps);
    const Vec3 x = p.x[i] - plate.origin();
    s.grains.push_back({x.x(), x.z(), p.radius[i], n.v_norm, n.horizontal, n.vertical});
  }
  return s;
}

}  // namespace

TrialGeometry TrialGeometryOf(const DemPlate& plate) {
  const Container& box = plate.world().container();
  TrialGeometry g;
  g.box_size_m = box.hi - box.lo;
  g.plate_size_m = plate.config().plate_size_m;
  g.p_BW_m = plate.origin() - box.lo;
  return g;
}

void SummarizeSweepTrial(SweepTrial& t) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  double peak = 0.0;
  for (const auto& s : t.samples) peak = std::max(peak, s.state.v_axis_mps);
  t.peak_speed_mps = peak;
  double f = 0.0, n = 0.0, f_all = 0.0, n_all = 0.0, mass = 0.0, thick = 0.0, off = 0.0;
  int count = 0;
  const double t_end = t.profile.DriveEnd();
  for (const auto& s : t.samples) {
    if (s.state.t_s <= t_end) t.final_depth_m = s.state.s_axis_m;
    if (s.state.t_s > t_end || s.state.v_axis_mps < 0.5 * peak) continue;
    f += s.state.f_friction_N;
    n += s.state.n_bottom_N;
    // The plate stays level (it only translates), so its bottom's normal is z.
    f_all += s.state.F_Po_W_N.head<2>().norm();
    n_all += s.state.F_Po_W_N.z();
    if (std::isfinite(s.added_mass.mass_kg)) {
      mass += s.added_mass.mass_kg;
      thick += s.added_mass.thickness_m;
      off += s.added_mass.offset_m;
      ++count;
    }
  }
  t.mu_eff_steady = n > 0.0 ? f / n : nan;
  t.mu_total_steady = n_all > 0.0 ? f_all / n_all : nan;
  t.added_mass_kg = count ? mass / count : nan;
  t.added_mass_thickness_m = count ? thick / count : nan;
  t.added_mass_offset_m = count ? off / count : nan;
  const TrialGeometry& g = t.geometry;
  t.floor_clearance_m = t.end_wall_clearance_m = nan;
  if (g.box_size_m.minCoeff() > 0.0 && !t.samples.empty()) {
    t.floor_clearance_m = t.end_wall_clearance_m = std::numeric_limits<double>::infinity();
    for (const auto& s : t.samples) {
      const Vec3 p_BPo = g.p_BW_m + s.state.p_WPo_m;
      t.floor_clearance_m = std::min(t.floor_clearance_m, p_BPo.z());
      const double behind = p_BPo.x() - 0.5 * g.plate_size_m.x();
      const double ahead = g.box_size_m.x() - (p_BPo.x() + 0.5 * g.plate_size_m.x());
      t.end_wall_clearance_m = std::min({t.end_wall_clearance_m, behind, ahead});
    }
  }
}

std::vector<std::string> BoxWarnings(const std::vector<SweepTrial>& trials, double reach_m) {
  std::vector<std::string> out;
  for (const SweepTrial& t : trials) {
    const struct {
      double clearance_m;
      const char* what;
      const char* remedy;
    } sides[] = {{t.floor_clearance_m, "floor", "a deeper bed (more grains)"},
                 {t.end_wall_clearance_m, "end wall", "a longer box"}};
    for (const auto& side : sides) {
      if (!(side.clearance_m < reach_m)) continue;  // NaN (unknown geometry) warns of nothing
      char b[320];
      std::snprintf(b, sizeof(b),
                    "at %g deg the plate came within %.0f mm of the %s, inside the %.0f mm the co-moving grains are "
                    "searched for (dem.added_mass.reach): that result may depend on the box; %s would tell",
                    t.angle_deg, 1e3 * side.clearance_m, side.what, 1e3 * reach_m, side.remedy);
      out.push_back(b);
    }
  }
  return out;
}

namespace {

constexpr char kSweepMagic[8] = {'G', 'H', 'S', 'W', 'E', 'E', 'P', '2'};

// Everything a sweep's results depend on besides the code: the bed, the plate, the options, the threads.
std::string SweepKey(const DemPlateConfig& c, const SweepOptions& o) {
  std::string key = BedKey(c.bed, c.bed_engine);
  auto add = [&key](const char* name, double v) {
    char b[64];
    std::snprintf(b, sizeof(b), " %s=%.17g", name, v);
    key += b;
  };
  add("plate_mass", c.plate_mass_kg);
  for (int a = 0; a < 3; ++a) add("plate_size", c.plate_size_m[a]);
  add("plate_friction", c.plate_friction);
  add("dt", c.TimeStep());
  add("rest_time_max", c.rest_time_max_s);
  add("added_mass_threshold", c.added_mass_threshold);
  add("added_mass_reach", c.added_mass_reach_m);
  add("threads", c.threads);
  for (double angle : o.angles_deg) add("angle", angle);
  add("fmax", o.f_max_N);
  add("tend", o.t_end_s);
  add("post", o.post_drive_s);
  add("max_steps", static_cast<double>(o.max_steps));
  add("sample_rate", o.sample_rate_hz);
  add("start_back_fraction", o.start_back_fraction);
  return key;
}

// The parts of a trial that are not recomputed from the options or by SummarizeSweepTrial.
void PutTrial(std::ostream& out, const SweepTrial& t) {
  core::PutRecord(out, t.angle_deg);
  core::PutRecord(out, t.start_back_m);
  core::PutVectorRecord(out, t.samples);
  core::PutRecord(out, static_cast<std::uint64_t>(t.slices.size()));
  for (const FieldSlice& s : t.slices) {
    core::PutRecord(out, s.t_s);
    core::PutRecord(out, s.plate);
    core::PutVectorRecord(out, s.grains);
  }
  core::PutRecord(out, t.metrics);
  core::PutRecord(out, t.bed);
  core::PutRecord(out, t.geometry);  // each angle's own: the plate rests elsewhere at every angle
  core::PutRecord(out, t.wall_time_s);
}

SweepTrial GetTrial(std::istream& in, const SweepOptions& o) {
  SweepTrial t;
  core::GetRecord(in, &t.angle_deg, "trial angle");
  core::GetRecord(in, &t.start_back_m, "trial start");
  core::GetVectorRecord(in, &t.samples, "trial samples");
  std::uint64_t slices = 0;
  core::GetRecord(in, &slices, "field slices");
  if (slices > 1000)
    throw std::runtime_error("checkpoint: " + std::to_string(slices) +
                             " field slices in one trial, expected at most 1000");
  t.slices.resize(slices);
  for (FieldSlice& s : t.slices) {
    core::GetRecord(in, &s.t_s, "field slice time");
    core::GetRecord(in, &s.plate, "field slice plate");
    core::GetVectorRecord(in, &s.grains, "field slice grains");
  }
  core::GetRecord(in, &t.metrics, "trial metrics");
  core::GetRecord(in, &t.bed, "bed stats");
  core::GetRecord(in, &t.geometry, "trial geometry");
  core::GetRecord(in, &t.wall_time_s, "trial wall time");
  t.profile = core::KickoffProfile::HalfSine(o.f_max_N, o.t_end_s, core::DegToRad(t.angle_deg));
  return t;
}

// A sweep's state between two sample steps: the finished trials, the one under way (if any) and the plate.
struct SweepCheckpoint {
  std::vector<SweepTrial> done;
  std::optional<SweepTrial> current;
  core::PlateTrial::Progress progress;
  std::unique_ptr<DemPlate> plate;
};

void WriteSweepCheckpoint(const std::string& path, const std::string& key, const std::vector<SweepTrial>& done,
                          const SweepTrial* current, const core::PlateTrial::Progress& progress,
                          const DemPlate& plate) {
  core::WriteCheckpointFile(path, kSweepMagic, key, [&](std::ostream& out) {
    core::PutRecord(out, static_cast<std::uint64_t>(done.size()));
    for (const SweepTrial& t : done) PutTrial(out, t);
    core::PutRecord(out, static_cast<std::uint8_t>(current != nullptr));
    if (current) {
      PutTrial(out, *current);
      core::PutRecord(out, progress);
    }
    plate.Save(out);
  });
}

std::optional<SweepCheckpoint> ReadSweepCheckpoint(const std::string& path, const std::string& key,
                                                   const DemPlateConfig& base, const SweepOptions& o) {
  std::optional<std::ifstream> in = core::OpenCheckpointFile(path, kSweepMagic, key, "sweep");
  if (!in) return std::nullopt;
  try {
    SweepCheckpoint c;
    std::uint64_t done = 0;
    core::GetRecord(*in, &done, "finished angles");
    if (done >= o.angles_deg.size())
      throw std::runtime_error("checkpoint: " + std::to_string(done) + " finished angles, expected fewer than the " +
                               std::to_string(o.angles_deg.size()) + " the sweep has");
    for (std::uint64_t k = 0; k < done; ++k) {
      c.done.push_back(GetTrial(*in, o));
      SummarizeSweepTrial(c.done.back());
    }
    std::uint8_t under_way = 0;
    core::GetRecord(*in, &under_way, "angle under way");
    if (under_way) {
      c.current = GetTrial(*in, o);
      core::GetRecord(*in, &c.progress, "trial progress");
    }
    c.plate = DemPlate::Load(base, *in);
    return c;
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("checkpoint '" + path + "': " + e.what());
  }
}

}  // namespace

std::vector<SweepTrial> RunSweep(const DemPlateConfig& base, const SweepOptions& o, const SweepProgress& progress,
                                 const DemProgress& bed_progress) {
  if (o.angles_deg.empty()) throw core::InvalidArgument("dem sweep: no angles");
  for (double angle : o.angles_deg) core::RequireIn("sweep angle", angle, core::Interval::OpenClosed(0.0, 90.0), "deg");
  core::RequireIn("sweep checkpoint interval", o.checkpoint.every_s, core::Interval::NonNegative(), "s");
  const Checkpointing& ckpt = o.checkpoint;
  const std::string key = ckpt.path.empty() ? std::string() : SweepKey(base, o);
  std::optional<SweepCheckpoint> resumed;
  if (ckpt.resume && !ckpt.path.empty()) resumed = ReadSweepCheckpoint(ckpt.path, key, base, o);
  std::vector<SweepTrial> out;
  // One bed preparation (or cache read) for all angles, unless a checkpoint holds the plate.
  std::unique_ptr<DemPlate> plate_backend =
      resumed ? std::move(resumed->plate) : std::make_unique<DemPlate>(base, bed_progress);
  DemPlate* plate = plate_backend.get();
  if (resumed) out = std::move(resumed->done);
  core::CheckpointClock clock(ckpt.every_s);
  auto save = [&](const SweepTrial* current, const core::PlateTrial::Progress& at) {
    WriteSweepCheckpoint(ckpt.path, key, out, current, at, *plate);
    clock.Written();
  };
  const double room = 0.5 * (base.bed.box_size_m.x() - base.plate_size_m.x());
  for (std::size_t a = out.size(); a < o.angles_deg.size(); ++a) {
    const double angle = o.angles_deg[a];
    const bool continuing = resumed && resumed->current.has_value();
    SweepTrial t = continuing ? std::move(*resumed->current) : SweepTrial{};
    const double wall_before = continuing ? t.wall_time_s : 0.0;
    std::unique_ptr<core::PlateTrial> trial;
    if (continuing) {
      resumed->current.reset();
      trial = std::make_unique<core::PlateTrial>(*plate, t.profile, o.post_drive_s, o.max_steps, resumed->progress);
    } else {
      t.angle_deg = angle;
      t.start_back_m = o.start_back_fraction * room * std::cos(core::DegToRad(angle));
      plate->SetPlateStartBack(t.start_back_m);
      t.profile = core::KickoffProfile::HalfSine(o.f_max_N, o.t_end_s, core::DegToRad(angle));
      trial = std::make_unique<core::PlateTrial>(*plate, t.profile, o.post_drive_s, o.max_steps);
    }
    const auto wall0 = std::chrono::steady_clock::now();
    auto wall = [&] {
      return wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    };
    const std::int64_t every = std::max<std::int64_t>(1, std::llround(1.0 / (o.sample_rate_hz * trial->TimeStep())));
    const std::int64_t mid_step = std::llround(0.5 * o.t_end_s / trial->TimeStep());
    const std::int64_t end_step = std::llround(o.t_end_s / trial->TimeStep());
    if (!continuing) t.samples.push_back({trial->State(), plate->added_mass(), core::HopPhase::kLoading});
    while (!trial->Done()) {
      std::int64_t target = trial->StepIndex() + every;
      for (std::int64_t special : {mid_step, end_step}) {
        if (trial->StepIndex() < special && special < target) target = special;
      }
      if (core::StopRequested()) {
        // Between two samples the state is whole: keep it, so a resume loses nothing of the intrusion.
        if (!ckpt.path.empty()) {
          t.wall_time_s = wall();
          save(&t, trial->progress());
        }
        throw core::Interrupted("sweep at " + core::FormatShort(angle) + " deg interrupted");
      }
      trial->StepUntil(target);
      t.samples.push_back({trial->State(), plate->added_mass(), trial->Metrics().phase});
      if (trial->StepIndex() == mid_step || trial->StepIndex() == end_step) {
        t.slices.push_back(TakeSlice(*plate, trial->State().t_s));
      }
      if (progress && t.samples.size() % 20 == 0) {
        progress(angle, static_cast<double>(trial->StepIndex()) / static_cast<double>(trial->TotalSteps()), wall());
      }
      if (!ckpt.path.empty() && !trial->Done() && clock.Due()) {
        t.wall_time_s = wall();
        save(&t, trial->progress());
      }
    }
    t.metrics = trial->Metrics();
    t.bed = plate->bed_stats();
    t.geometry = TrialGeometryOf(*plate);
    t.wall_time_s = wall();
    SummarizeSweepTrial(t);
    out.push_back(std::move(t));
    if (!ckpt.path.empty() && out.size() < o.angles_deg.size()) save(nullptr, {});
  }
  if (!ckpt.path.empty()) std::remove(ckpt.path.c_str());
  return out;
}

const std::vector<SweepColumn>& SweepColumns() {
  static const std::vector<SweepColumn> columns{
      {"angle_deg", &SweepTrial::angle_deg, "angle", 1.0, -1},
      {"final_depth_m", &SweepTrial::final_depth_m, "depth[mm]", 1e3, 1},
      {"peak_speed_mps", &SweepTrial::peak_speed_mps, "peak v[m/s]", 1.0, 3},
      {"mu_eff_steady", &SweepTrial::mu_eff_steady, "mu_eff", 1.0, 3},
      {"added_mass_kg", &SweepTrial::added_mass_kg, "added mass[kg]", 1.0, 3},
      {"added_mass_thickness_m", &SweepTrial::added_mass_thickness_m, "thickness[mm]", 1e3, 1},
      {"added_mass_offset_m", &SweepTrial::added_mass_offset_m, "offset[mm]", 1e3, 1},
      {"mu_total_steady", &SweepTrial::mu_total_steady, "mu_total", 1.0, 3},
      {"floor_clearance_m", &SweepTrial::floor_clearance_m, "floor[mm]", 1e3, 1},
      {"end_wall_clearance_m", &SweepTrial::end_wall_clearance_m, "end wall[mm]", 1e3, 1},
  };
  return columns;
}

namespace {

std::string AngleTag(double a) {
  char b[16];
  std::snprintf(b, sizeof(b), "%g", a);
  return b;
}

std::ofstream Open(const std::string& path) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write '" + path + "'");
  f.precision(9);
  return f;
}

}  // namespace

void WriteSweep(const std::vector<SweepTrial>& trials, const std::string& dir, const std::string& source) {
  for (const SweepTrial& t : trials) {
    std::ofstream f = Open(dir + "/trial_" + AngleTag(t.angle_deg) + ".csv");
    f << "t,F_drive,s_axis,v_axis,dx,depth_z,N_bottom,F_friction,mu_eff,F_total_x,F_total_y,F_total_z,"
         "bottom_n,bottom_t,top_n,top_t,front_n,front_t,back_n,back_t,left_n,left_t,right_n,right_t,"
         "added_mass,added_mass_thickness,added_mass_offset,phase\n";
    for (const TrialSample& s : t.samples) {
      const core::PlateState& p = s.state;
      f << p.t_s << ',' << p.drive_force_N << ',' << p.s_axis_m << ',' << p.v_axis_mps << ',' << p.p_WPo_m.x() << ','
        << -p.p_WPo_m.z() << ',' << p.n_bottom_N << ',' << p.f_friction_N << ','
        << core::EffectiveFriction(p.f_friction_N, p.n_bottom_N) << ',' << p.F_Po_W_N.x() << ',' << p.F_Po_W_N.y()
        << ',' << p.F_Po_W_N.z();
      for (const auto& face : p.faces) f << ',' << face.normal_W.norm() << ',' << face.tangential_W.norm();
      f << ',' << s.added_mass.mass_kg << ',' << s.added_mass.thickness_m << ',' << s.added_mass.offset_m << ','
        << core::PhaseName(s.phase) << '\n';
    }
    for (const FieldSlice& sl : t.slices) {
      char name[64];
      std::snprintf(name, sizeof(name), "/field_%s_t%.0fms.csv", AngleTag(t.angle_deg).c_str(), sl.t_s * 1e3);
      std::ofstream g = Open(dir + name);
      g << "# plate bottom centre x=" << sl.plate.p_WPo_m.x() << " z=" << sl.plate.p_WPo_m.z()
        << " v_axis=" << sl.plate.v_axis_mps << " angle_deg=" << t.angle_deg << "\n";
      g << "x,z,radius,v_norm,v_norm_horizontal,v_norm_vertical\n";
      for (const SliceGrain& q : sl.grains) {
        g << q.x << ',' << q.z << ',' << q.radius << ',' << q.v_norm << ',' << q.horizontal << ',' << q.vertical
          << '\n';
      }
    }
  }
  std::ofstream s = Open(dir + "/sweep.csv");
  const std::vector<SweepColumn>& columns = SweepColumns();
  for (std::size_t c = 0; c < columns.size(); ++c) s << (c ? "," : "") << columns[c].name;
  s << '\n';
  for (const SweepTrial& t : trials) {
    for (std::size_t c = 0; c < columns.size(); ++c) s << (c ? "," : "") << t.*columns[c].field;
    s << '\n';
  }
  // mu(theta) for the ROM, sorted by angle as its table requires.
  std::map<double, double> table;
  for (const SweepTrial& t : trials) {
    if (std::isfinite(t.mu_eff_steady)) table[t.angle_deg] = std::min(2.0, std::max(0.0, t.mu_eff_steady));
  }
  std::ofstream y = Open(dir + "/friction_table.yaml");
  y << "# Steady effective friction mu_eff = F_friction / N_bottom (eq. 3) per kick angle, measured by dem_sweep\n"
    << "# from " << source << ". Use as terrain.friction.table of a ROM config (mode: table).\n";
  std::string angles, mus;
  for (const auto& [a, m] : table) {
    angles += (angles.empty() ? "" : ", ") + FormatNumber(a);
    mus += (mus.empty() ? "" : ", ") + FormatNumber(std::round(m * 1e4) / 1e4);
  }
  y << "angle_deg: [" << angles << "]\nmu: [" << mus << "]\n";
}

}  // namespace granular_hopper::dem
