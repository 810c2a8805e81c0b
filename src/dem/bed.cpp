#include "granular_hopper/dem/bed.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <numeric>
#include <optional>
#include <random>
#include <sstream>
#include <unordered_map>

#include "granular_hopper/core/binary_io.h"
#include "granular_hopper/core/checkpoint_file.h"
#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/stop.h"

namespace granular_hopper::dem {

using core::FormatNumber;
using core::FormatShort;
using core::Interval;
using core::InvalidArgument;
using core::RequireIn;

namespace {
constexpr const char* kBedFormat = "GHBED1";
// Bump when the preparation procedure changes, or the engine sums forces in another order (a bed made on several
// threads then differs by rounding), so old cache files are not mistaken for new ones.
constexpr const char* kPrepVersion = "prep-v2";

std::uint64_t Fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}
}  // namespace

namespace {

// A field's accessors from its member pointer, as plain functions the tables can hold.
template <typename>
struct MemberOf;
template <typename S, typename T>
struct MemberOf<T S::*> {
  using Spec = S;
  using Type = T;
};
template <auto M>
double Get(const typename MemberOf<decltype(M)>::Spec& s) {
  return static_cast<double>(s.*M);
}
template <auto M>
void Set(typename MemberOf<decltype(M)>::Spec& s, double v) {
  s.*M = static_cast<typename MemberOf<decltype(M)>::Type>(v);
}

}  // namespace

// Upper ends no granular bed reaches, so that a slip of a few orders of magnitude is refused rather than run: a
// 10 cm grain is a boulder, osmium is 2.3e4 kg/m^3, diamond's modulus 1.2e12 Pa; a preparation of more than minutes
// of settling is a typo (the paper's bed settles in well under a second). A field a contact law checks (Poisson
// ratio, restitution, friction) has no range of its own: the law's is the one, reported by Validate under the key.
const Interval kLaw = Interval::Any();

const std::vector<SpecField<GrainSpec>>& GrainSpecFields() {
  static const std::vector<SpecField<GrainSpec>> fields{
      {"radius", "m", Interval::OpenClosed(0.0, 0.1), false, "r", Get<&GrainSpec::radius_m>, Set<&GrainSpec::radius_m>},
      {"radius_spread", "", Interval{0.0, 0.5, false, true}, false, "spread", Get<&GrainSpec::radius_spread>,
       Set<&GrainSpec::radius_spread>},
      {"density", "kg/m^3", Interval::OpenClosed(0.0, 3e4), false, "rho", Get<&GrainSpec::density_kg_m3>,
       Set<&GrainSpec::density_kg_m3>},
      {"youngs_modulus", "Pa", Interval::OpenClosed(0.0, 2e12), false, "E", Get<&GrainSpec::youngs_modulus_Pa>,
       Set<&GrainSpec::youngs_modulus_Pa>},
      {"poisson_ratio", "", kLaw, false, "nu", Get<&GrainSpec::poisson_ratio>, Set<&GrainSpec::poisson_ratio>},
      {"restitution", "", kLaw, false, "e", Get<&GrainSpec::restitution>, Set<&GrainSpec::restitution>},
      {"friction", "", kLaw, false, "mu", Get<&GrainSpec::friction>, Set<&GrainSpec::friction>},
      {"wall_friction", "", kLaw, false, "mu_wall", Get<&GrainSpec::wall_friction>, Set<&GrainSpec::wall_friction>},
      {"rolling_friction", "", kLaw, false, "mu_r", Get<&GrainSpec::rolling_friction>,
       Set<&GrainSpec::rolling_friction>},
      {"rolling_stiffness", "N/m", Interval::OpenClosed(0.0, 1e9), false, "k_r",
       Get<&GrainSpec::rolling_stiffness_N_per_m>, Set<&GrainSpec::rolling_stiffness_N_per_m>},
      {"rolling_damping", "N s/m", Interval::Closed(0.0, 1e6), false, "g_r", Get<&GrainSpec::rolling_damping_Ns_per_m>,
       Set<&GrainSpec::rolling_damping_Ns_per_m>},
  };
  return fields;
}

const std::vector<SpecField<BedSpec>>& BedSpecFields() {
  static const std::vector<SpecField<BedSpec>> fields{
      {"count", "", Interval::Closed(1.0, 2.0e9), true, "N", Get<&BedSpec::count>, Set<&BedSpec::count>},
      {"seed", "", Interval::Closed(0.0, 4294967295.0), true, "seed", Get<&BedSpec::seed>, Set<&BedSpec::seed>},
      {"cloud_solid_fraction", "", Interval{0.0, 0.36, true, false}, false, "phi0", Get<&BedSpec::cloud_solid_fraction>,
       Set<&BedSpec::cloud_solid_fraction>},
      {"packing_youngs_modulus", "Pa", Interval::OpenClosed(0.0, 2e12), false, "E_pack",
       Get<&BedSpec::packing_youngs_modulus_Pa>, Set<&BedSpec::packing_youngs_modulus_Pa>},
      {"packing_rolling_friction", "", kLaw, false, "mu_r_pack", Get<&BedSpec::packing_rolling_friction>,
       Set<&BedSpec::packing_rolling_friction>},
      {"packing_friction", "", kLaw, false, "mu_pack", Get<&BedSpec::packing_friction>,
       Set<&BedSpec::packing_friction>},
      {"packing_drag", "1/s", Interval::Closed(0.0, 1e4), false, "drag", Get<&BedSpec::packing_drag_per_s>,
       Set<&BedSpec::packing_drag_per_s>},
      {"stiffening_stages", "", Interval::Closed(0.0, 100.0), true, "stages", Get<&BedSpec::stiffening_stages>,
       Set<&BedSpec::stiffening_stages>},
      {"time_step_fraction", "", Interval::OpenClosed(0.0, 0.5), false, "dt_frac", Get<&BedSpec::time_step_fraction>,
       Set<&BedSpec::time_step_fraction>},
      {"settle_time", "s", Interval::OpenClosed(0.0, 100.0), false, "t_settle", Get<&BedSpec::settle_time_s>,
       Set<&BedSpec::settle_time_s>},
      {"stage_time", "s", Interval::Closed(0.0, 10.0), false, "t_stage", Get<&BedSpec::stage_time_s>,
       Set<&BedSpec::stage_time_s>},
      {"rest_kinetic_energy", "J", Interval::OpenClosed(0.0, 1.0), false, "ke_rest",
       Get<&BedSpec::rest_kinetic_energy_J>, Set<&BedSpec::rest_kinetic_energy_J>},
      {"final_relax_time", "s", Interval::Closed(0.0, 100.0), false, "t_relax", Get<&BedSpec::final_relax_time_s>,
       Set<&BedSpec::final_relax_time_s>},
  };
  return fields;
}

namespace {

template <typename Spec>
void ValidateFields(const Spec& s, const std::vector<SpecField<Spec>>& fields, const std::string& section) {
  for (const SpecField<Spec>& f : fields) RequireIn(section + " " + f.key, f.get(s), f.range, f.unit);
}

}  // namespace

void GrainSpec::Validate() const {
  ValidateFields(*this, GrainSpecFields(), "grain");
  // The laws' own checks, under the keys their coefficients come from.
  core::CheckAs("grain youngs_modulus/poisson_ratio", [&] { HertzNormal(youngs_modulus_Pa, poisson_ratio); });
  core::CheckAs("grain restitution", [&] { RestitutionDamping::AlphaForRestitution(restitution); });
  core::CheckAs("grain friction", [&] { MindlinTangential(friction, 1.0); });
  core::CheckAs("grain wall_friction", [&] { MindlinTangential(wall_friction, 1.0); });
  core::CheckAs("grain rolling_stiffness/rolling_damping/rolling_friction",
                [&] { SdsRolling(rolling_stiffness_N_per_m, rolling_damping_Ns_per_m, rolling_friction); });
}

void BedSpec::Validate() const {
  grain.Validate();
  for (int a = 0; a < 3; ++a) RequireIn("bed box size", box_size_m[a], Interval::Positive(), "m");
  ValidateFields(*this, BedSpecFields(), "bed");
  core::CheckAs("bed packing_rolling_friction", [&] {
    SdsRolling(grain.rolling_stiffness_N_per_m, grain.rolling_damping_Ns_per_m, packing_rolling_friction);
  });
  core::CheckAs("bed packing_friction", [&] { MindlinTangential(packing_friction, 1.0); });
  RequireIn("bed threads", threads, Interval::Closed(1, 1024));
  RequireIn("bed gravity", gravity_mps2, Interval::Closed(0.1, 1000.0), "m/s^2");
}

std::string BedSpec::CacheKey() const {
  std::ostringstream k;
  auto f = [&k](const char* name, double v) { k << name << '=' << FormatNumber(v) << ';'; };
  k << kPrepVersion << ';';
  for (const SpecField<GrainSpec>& g : GrainSpecFields()) f(g.cache_token, g.get(grain));
  f("Lx", box_size_m.x());
  f("Ly", box_size_m.y());
  f("Lz", box_size_m.z());
  for (const SpecField<BedSpec>& b : BedSpecFields()) f(b.cache_token, b.get(*this));
  // The thread count changes rounding, hence the bed.
  f("threads", threads);
  f("g", gravity_mps2);
  return k.str();
}

Container BedContainer(const BedSpec& spec) {
  Container c;
  c.lo = Vec3::Zero();
  c.hi = spec.box_size_m;
  c.has_lid = false;
  return c;
}

namespace {

// Peak memory per grain of a preparation: 0.88 GB measured at 9 x 10^5 grains (the grains' state, the contact
// histories and the neighbour lists), rounded up.
constexpr double kBytesPerGrain = 1000.0;
// The intrusion's measured rate on 2 threads, for the time estimate only [particle-steps/s].
constexpr double kParticleStepsPerSecond = 1e7;
// The random cloud places this many grains between stop checks (a few milliseconds of work).
constexpr std::size_t kCloudPollGrains = 65536;

double MemoryAvailableBytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  double kb = 0.0;
  std::string unit;
  while (in >> key >> kb >> unit) {
    if (key == "MemAvailable:") return kb * 1024.0;
  }
  return std::numeric_limits<double>::infinity();  // unknown: not checked
}

std::string Bytes(double bytes) {
  char s[32];
  if (bytes < 1e9) {
    std::snprintf(s, sizeof(s), "%.3g MB", bytes / 1e6);
  } else {
    std::snprintf(s, sizeof(s), bytes < 1e10 ? "%.2g GB" : "%.0f GB", bytes / 1e9);
  }
  return s;
}

}  // namespace

std::vector<PreparationPhase> PreparationSchedule(const BedSpec& spec) {
  spec.Validate();
  const GrainSpec& g = spec.grain;
  const double r_min = g.radius_m * (1.0 - g.radius_spread);
  auto phase = [&](std::string name, const GrainSpec& laws, double max_time_s, double min_time_s, double rest_ke) {
    PreparationPhase p;
    p.name = std::move(name);
    p.laws = laws;
    p.dt_s = spec.time_step_fraction *
             RayleighTimeStep(r_min, g.density_kg_m3, HertzNormal(laws.youngs_modulus_Pa, g.poisson_ratio));
    p.steps = std::max<std::int64_t>(1, std::llround(max_time_s / p.dt_s));
    p.min_steps = std::llround(min_time_s / p.dt_s);
    p.chunk_steps = std::max<std::int64_t>(100, p.steps / 100);
    p.rest_ke_per_grain_J = rest_ke;
    return p;
  };
  GrainSpec packing = g;
  packing.friction = spec.packing_friction;
  packing.rolling_friction = spec.packing_rolling_friction;
  packing.youngs_modulus_Pa = spec.packing_youngs_modulus_Pa;
  std::vector<PreparationPhase> out;
  // The grains must at least have time to fall.
  const double fall_time = std::sqrt(2.0 * spec.box_size_m.z() / spec.gravity_mps2);
  out.push_back(
      phase("settle", packing, std::max(spec.settle_time_s, fall_time), fall_time, spec.rest_kinetic_energy_J));
  const double E0 = spec.packing_youngs_modulus_Pa, E1 = g.youngs_modulus_Pa;
  for (int s = 1; s <= spec.stiffening_stages; ++s) {
    packing.youngs_modulus_Pa = E0 * std::pow(E1 / E0, static_cast<double>(s) / spec.stiffening_stages);
    out.push_back(phase("stiffen " + std::to_string(s), packing, spec.stage_time_s, spec.stage_time_s, 0.0));
  }
  // The paper resets the rolling resistance before the intrusion.
  out.push_back(phase("relax", g, spec.final_relax_time_s, 0.0, spec.rest_kinetic_energy_J));
  return out;
}

BedEstimate EstimateBed(const BedSpec& spec) {
  spec.Validate();
  const GrainSpec& g = spec.grain;
  BedEstimate e;
  const double n = static_cast<double>(spec.count);
  e.bytes = n * kBytesPerGrain;
  // Radii uniform in r (1 +- spread): the mean of (1 + s u)^3 over u in [-1, 1] is 1 + s^2.
  const double volume = n * SphereVolume(g.radius_m) * (1.0 + g.radius_spread * g.radius_spread);
  const double r_max = g.radius_m * (1.0 + g.radius_spread);
  const double area = (spec.box_size_m.x() - 2.0 * r_max) * (spec.box_size_m.y() - 2.0 * r_max);
  e.cloud_height_m =
      area > 0.0 ? volume / (spec.cloud_solid_fraction * area) + 2.0 * r_max : std::numeric_limits<double>::infinity();
  double total = 0.0;
  for (const PreparationPhase& phase : PreparationSchedule(spec)) total += static_cast<double>(phase.steps);
  e.particle_steps = n * total;
  return e;
}

std::string BedEstimate::Describe(std::int64_t count) const {
  const double seconds = particle_steps / kParticleStepsPerSecond;
  const std::string time = seconds < 120.0    ? FormatShort(seconds, 3) + " s"
                           : seconds < 7200.0 ? FormatShort(seconds / 60.0, 3) + " min"
                                              : FormatShort(seconds / 3600.0, 3) + " h";
  return std::to_string(count) + " grains: about " + Bytes(bytes) + ", at most " + FormatShort(particle_steps, 2) +
         " particle-steps (~" + time + " at " + FormatShort(kParticleStepsPerSecond) + " particle-steps/s)";
}

BedEstimate RequireBedFits(const BedSpec& spec) {
  const BedEstimate e = EstimateBed(spec);
  const double r_max = spec.grain.radius_m * (1.0 + spec.grain.radius_spread);
  if (!(spec.box_size_m.x() > 2.0 * r_max && spec.box_size_m.y() > 2.0 * r_max))
    throw InvalidArgument("bed box " + FormatNumber(spec.box_size_m.x()) + " x " + FormatNumber(spec.box_size_m.y()) +
                          " m is narrower than a grain");
  // The open top has a ceiling one box height above the rim (DemWorld's escape check).
  if (e.cloud_height_m > 1.9 * spec.box_size_m.z()) {
    throw InvalidArgument("bed: " + std::to_string(spec.count) + " grains at solid fraction " +
                          FormatNumber(spec.cloud_solid_fraction) + " need a cloud " + FormatShort(e.cloud_height_m) +
                          " m high; the box is " + FormatNumber(spec.box_size_m.z()) +
                          " m high (make it taller or wider, or use fewer grains)");
  }
  const double available = MemoryAvailableBytes();
  if (e.bytes > available) {
    throw InvalidArgument("bed: " + e.Describe(spec.count) + ", more memory than the " + Bytes(available) +
                          " this machine has available: use fewer grains (dem.bed.count) or a machine with more "
                          "memory");
  }
  return e;
}

Particles RandomCloud(const BedSpec& spec) {
  RequireBedFits(spec);
  const GrainSpec& g = spec.grain;
  std::mt19937_64 rng(spec.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<double> radii(static_cast<std::size_t>(spec.count));
  double volume = 0.0;
  for (double& r : radii) {
    r = g.radius_m * (1.0 + g.radius_spread * (2.0 * unit(rng) - 1.0));
    volume += SphereVolume(r);
  }
  const double r_max = g.radius_m * (1.0 + g.radius_spread);
  const Vec3 size = spec.box_size_m;
  const double area = (size.x() - 2.0 * r_max) * (size.y() - 2.0 * r_max);    // > 0: RequireBedFits
  double height = volume / (spec.cloud_solid_fraction * area) + 2.0 * r_max;  // grows if the tail needs a layer
  // Random sequential addition with a hash grid for the overlap checks.
  const double cell = 2.0 * r_max;
  const int nx = std::max(1, static_cast<int>(size.x() / cell)), ny = std::max(1, static_cast<int>(size.y() / cell));
  int nz = std::max(1, static_cast<int>(height / cell) + 1);  // grows with the cloud (z is the slowest index)
  std::vector<std::vector<std::int32_t>> grid(static_cast<std::size_t>(nx) * ny * nz);
  auto cell_of = [&](const Vec3& x, int* c) {
    c[0] = std::min(nx - 1, std::max(0, static_cast<int>(x.x() / cell)));
    c[1] = std::min(ny - 1, std::max(0, static_cast<int>(x.y() / cell)));
    c[2] = std::min(nz - 1, std::max(0, static_cast<int>(x.z() / cell)));
  };
  std::vector<Vec3> pos(radii.size(), Vec3::Zero());
  // Tries to place grain i with its centre between heights z_lo + r and z_hi - r.
  auto place = [&](std::size_t i, double z_lo, double z_hi) {
    const double r = radii[i];
    for (int attempt = 0; attempt < 10000; ++attempt) {
      const Vec3 x(r + (size.x() - 2 * r) * unit(rng), r + (size.y() - 2 * r) * unit(rng),
                   z_lo + r + (z_hi - z_lo - 2 * r) * unit(rng));
      int c[3];
      cell_of(x, c);
      bool free = true;
      for (int dz = -1; dz <= 1 && free; ++dz)
        for (int dy = -1; dy <= 1 && free; ++dy)
          for (int dx = -1; dx <= 1 && free; ++dx) {
            const int cx = c[0] + dx, cy = c[1] + dy, cz = c[2] + dz;
            if (cx < 0 || cy < 0 || cz < 0 || cx >= nx || cy >= ny || cz >= nz) continue;
            for (std::int32_t j : grid[(static_cast<std::size_t>(cz) * ny + cy) * nx + cx]) {
              const double rr = r + radii[j];
              if ((x - pos[j]).squaredNorm() < rr * rr) {
                free = false;
                break;
              }
            }
          }
      if (free) {
        grid[(static_cast<std::size_t>(c[2]) * ny + c[1]) * nx + c[0]].push_back(static_cast<std::int32_t>(i));
        pos[i] = x;
        return true;
      }
    }
    return false;
  };
  // Near its jamming limit random addition finds no hole for a few of the last grains of a big cloud: those go
  // into a layer on top at half the solid fraction, and again until every grain has a place.
  std::vector<std::size_t> left;
  for (std::size_t i = 0; i < radii.size(); ++i) {
    if (i % kCloudPollGrains == 0 && core::StopRequested())
      throw core::Interrupted("bed preparation (random cloud) interrupted");
    if (!place(i, 0.0, height)) left.push_back(i);
  }
  while (!left.empty()) {
    double left_volume = 0.0;
    for (std::size_t i : left) left_volume += SphereVolume(radii[i]);
    const double lo_z = height;
    height += left_volume / (0.5 * spec.cloud_solid_fraction * area) + 2.0 * r_max;
    if (height > 1.9 * size.z()) {
      throw InvalidArgument("bed: no room for grain " + std::to_string(left.front()) + " of " +
                            std::to_string(spec.count) + " in the random cloud, even in a cloud " +
                            FormatNumber(height) + " m high; lower cloud_solid_fraction (" +
                            FormatNumber(spec.cloud_solid_fraction) + ") or make the box taller");
    }
    nz = std::max(1, static_cast<int>(height / cell) + 1);
    grid.resize(static_cast<std::size_t>(nx) * ny * nz);
    std::vector<std::size_t> still;
    for (std::size_t i : left) {
      if (!place(i, lo_z, height)) still.push_back(i);
    }
    left.swap(still);
  }
  // Store the grains in cell order (z, then y, then x), so neighbours sit close in memory.
  std::vector<std::size_t> order(pos.size());
  std::vector<std::int64_t> key(pos.size());
  for (std::size_t i = 0; i < pos.size(); ++i) {
    int c[3];
    cell_of(pos[i], c);
    key[i] = (static_cast<std::int64_t>(c[2]) * ny + c[1]) * nx + c[0];
    order[i] = i;
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return key[a] < key[b]; });
  Particles p;
  p.Reserve(pos.size());
  for (std::size_t i : order) p.Add(pos[i], radii[i], g.density_kg_m3);
  return p;
}

ContactModel GrainGrainModel(const GrainSpec& g, double E, double rolling_friction) {
  return ContactModel(HertzNormal(E, g.poisson_ratio), RestitutionDamping(g.restitution),
                      MindlinTangential(g.friction, 1.0),
                      SdsRolling(g.rolling_stiffness_N_per_m, g.rolling_damping_Ns_per_m, rolling_friction));
}

ContactModel GrainWallModel(const GrainSpec& g, double E, double rolling_friction) {
  return ContactModel(HertzNormal(E, g.poisson_ratio), RestitutionDamping(g.restitution),
                      MindlinTangential(g.wall_friction, 1.0),
                      SdsRolling(g.rolling_stiffness_N_per_m, g.rolling_damping_Ns_per_m, rolling_friction));
}

BedStats MeasureBed(const Particles& p, const Container& box) {
  BedStats s;
  if (p.size() == 0) return s;
  double r_mean = 0.0;
  for (double r : p.radius) r_mean += r;
  r_mean /= static_cast<double>(p.size());
  const double d = 2.0 * r_mean;
  // Surface: mean over one-diameter columns of the highest grain top.
  const int nx = std::max(1, static_cast<int>((box.hi.x() - box.lo.x()) / d));
  const int ny = std::max(1, static_cast<int>((box.hi.y() - box.lo.y()) / d));
  std::vector<double> top(static_cast<std::size_t>(nx) * ny, -std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const int cx = std::min(nx - 1, std::max(0, static_cast<int>((p.x[i].x() - box.lo.x()) / d)));
    const int cy = std::min(ny - 1, std::max(0, static_cast<int>((p.x[i].y() - box.lo.y()) / d)));
    double& t = top[static_cast<std::size_t>(cy) * nx + cx];
    t = std::max(t, p.x[i].z() + p.radius[i]);
  }
  double sum = 0.0;
  int columns = 0;
  for (double t : top) {
    if (std::isfinite(t)) {
      sum += t;
      ++columns;
    }
  }
  s.surface_z_m = columns ? sum / columns : box.lo.z();
  const Vec3 lo(box.lo.x() + 2 * d, box.lo.y() + 2 * d, box.lo.z() + 2 * d);
  const Vec3 hi(box.hi.x() - 2 * d, box.hi.y() - 2 * d, s.surface_z_m - 3 * d);
  // A core thinner than two diameters holds too few centres for a meaningful solid fraction.
  if (!((hi - lo).array() > 2.0 * d).all()) {
    s.porosity = std::numeric_limits<double>::quiet_NaN();  // bed too small for a core region
    return s;
  }
  s.core_volume_m3 = (hi - lo).prod();
  double solid = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3& x = p.x[i];
    if ((x.array() > lo.array()).all() && (x.array() < hi.array()).all()) {
      solid += SphereVolume(p.radius[i]);
      ++s.core_grains;
    }
  }
  s.porosity = 1.0 - solid / s.core_volume_m3;
  return s;
}

namespace {

// Runs a phase until its kinetic-energy check ends it or its steps are done, starting `done` steps into it (a
// resumed checkpoint). After each chunk that does not end the phase, at_chunk(done) may write a checkpoint: the
// loop continues from there exactly as it would have.
void RunPhase(DemWorld& w, const PreparationPhase& phase, const BedProgress& progress, std::int64_t done = 0,
              const std::function<void(std::int64_t)>& at_chunk = nullptr) {
  const double n = static_cast<double>(w.particles().size());
  // A stop request is seen within ~10^6 particle-steps (a tenth of a second at the measured rate), whatever the size.
  const std::int64_t poll = std::max<std::int64_t>(1, static_cast<std::int64_t>(1e6 / std::max(n, 1.0)));
  while (done < phase.steps) {
    const std::int64_t steps = std::min(phase.chunk_steps, phase.steps - done);
    for (std::int64_t k = 0; k < steps; k += poll) {
      if (core::StopRequested()) throw core::Interrupted("bed preparation (" + phase.name + ") interrupted");
      w.Run(std::min(poll, steps - k));
    }
    done += steps;
    const double ke = w.KineticEnergy() / n;
    if (progress) progress(phase.name, static_cast<double>(done) / static_cast<double>(phase.steps), ke);
    if (done >= phase.min_steps && ke < phase.rest_ke_per_grain_J) break;
    if (at_chunk && done < phase.steps) at_chunk(done);
  }
}

// Version 2: the key and the records in core/binary_io.h form.
constexpr char kCheckpointMagic[8] = {'G', 'H', 'B', 'E', 'D', 'C', 'K', '2'};

struct BedCheckpoint {
  int phase = 0;          // 0 settle, 1..stages stiffening, stages + 1 relax
  std::int64_t done = 0;  // steps into it
};

void WriteBedCheckpoint(const std::string& path, const std::string& key, const BedCheckpoint& at, const DemWorld& w) {
  core::WriteCheckpointFile(path, kCheckpointMagic, key, [&](std::ostream& out) {
    core::PutRecord(out, at);
    w.Save(out);
  });
}

std::optional<DemWorld> ReadBedCheckpoint(const std::string& path, const std::string& key, BedCheckpoint* at) {
  std::optional<std::ifstream> in = core::OpenCheckpointFile(path, kCheckpointMagic, key, "bed");
  if (!in) return std::nullopt;
  try {
    core::GetRecord(*in, at, "preparation phase");
    return DemWorld::Load(*in);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("checkpoint '" + path + "': " + e.what());
  }
}

}  // namespace

Particles PrepareBed(const BedSpec& spec, const BedProgress& progress, BedStats* stats, const Checkpointing& ckpt) {
  const BedEstimate estimate = RequireBedFits(spec);
  if (progress) progress("estimate: " + estimate.Describe(spec.count), 0.0, 0.0);
  RequireIn("checkpoint interval", ckpt.every_s, Interval::NonNegative(), "s");
  const Container box = BedContainer(spec);
  const std::vector<PreparationPhase> schedule = PreparationSchedule(spec);
  const int phases = static_cast<int>(schedule.size());
  const std::string key = spec.CacheKey();
  BedCheckpoint at;
  std::optional<DemWorld> resumed;
  if (ckpt.resume && !ckpt.path.empty()) resumed = ReadBedCheckpoint(ckpt.path, key, &at);
  if (resumed && progress) progress("resumed from '" + ckpt.path + "'", 0.0, 0.0);
  const bool resuming = resumed.has_value();
  if (resuming && (at.phase < 0 || at.phase >= phases || at.done < 0))
    throw std::runtime_error("checkpoint '" + ckpt.path + "' is corrupt: phase " + std::to_string(at.phase) +
                             ", step " + std::to_string(at.done));
  // The first phase's laws and step are the world's from the start; a resumed world holds its phase's.
  DemWorld w = resuming ? std::move(*resumed) : [&] {
    const PreparationPhase& first = schedule.front();
    DemSettings settings;
    settings.dt_s = first.dt_s;
    settings.threads = spec.threads;
    settings.viscous_drag = spec.packing_drag_per_s;
    settings.gravity = Vec3(0.0, 0.0, -spec.gravity_mps2);
    return DemWorld(RandomCloud(spec), box,
                    GrainGrainModel(first.laws, first.laws.youngs_modulus_Pa, first.laws.rolling_friction),
                    GrainWallModel(first.laws, first.laws.youngs_modulus_Pa, first.laws.rolling_friction), settings);
  }();
  core::CheckpointClock clock(ckpt.every_s);
  for (int k = resuming ? at.phase : 0; k < phases; ++k) {
    const PreparationPhase& phase = schedule[static_cast<std::size_t>(k)];
    const bool continued = resuming && k == at.phase;
    if (k > 0 && !continued) {
      w.SetGrainGrainModel(GrainGrainModel(phase.laws, phase.laws.youngs_modulus_Pa, phase.laws.rolling_friction));
      w.SetGrainWallModel(GrainWallModel(phase.laws, phase.laws.youngs_modulus_Pa, phase.laws.rolling_friction));
      w.SetTimeStep(phase.dt_s);
    }
    // At most every ckpt.every_s of wall time, between chunks.
    RunPhase(w, phase, progress, continued ? at.done : 0, [&, k](std::int64_t done) {
      if (ckpt.path.empty() || !clock.Due()) return;
      WriteBedCheckpoint(ckpt.path, key, {k, done}, w);
      clock.Written();
    });
  }
  if (!ckpt.path.empty()) std::remove(ckpt.path.c_str());

  Particles out = w.particles();
  std::fill(out.v.begin(), out.v.end(), Vec3::Zero());
  std::fill(out.w.begin(), out.w.end(), Vec3::Zero());
  if (stats) *stats = MeasureBed(out, box);
  return out;
}

namespace {

// Spreads the low 21 bits of v to every third bit (for a 63-bit 3D Morton key).
std::uint64_t SpreadBits3(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

}  // namespace

Particles TileBed(const Particles& bed, const Vec3& box_size_m, int nx, int ny) {
  RequireIn("tiles along x", nx, Interval::Closed(1, 1000), "");
  RequireIn("tiles along y", ny, Interval::Closed(1, 1000), "");
  Particles out;
  out.Reserve(bed.size() * static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny));
  for (int ty = 0; ty < ny; ++ty) {
    for (int tx = 0; tx < nx; ++tx) {
      const Vec3 shift(tx * box_size_m.x(), ty * box_size_m.y(), 0.0);
      for (std::size_t i = 0; i < bed.size(); ++i) {
        out.x.push_back(bed.x[i] + shift);
        out.v.push_back(bed.v[i]);
        out.w.push_back(bed.w[i]);
        out.radius.push_back(bed.radius[i]);
        out.mass.push_back(bed.mass[i]);
        out.inv_mass.push_back(bed.inv_mass[i]);
        out.inv_inertia.push_back(bed.inv_inertia[i]);
      }
    }
  }
  return out;
}

void SortSpatially(Particles& p, double cell_m) {
  RequireIn("spatial sort cell size", cell_m, Interval::Positive(), "m");
  const std::size_t n = p.size();
  if (n < 2) return;
  Vec3 lo = p.x[0];
  for (const Vec3& x : p.x) lo = lo.cwiseMin(x);
  std::vector<std::uint64_t> key(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t k = 0;
    for (int a = 0; a < 3; ++a) {
      const auto c = static_cast<std::uint64_t>(std::min(2097151.0, std::floor((p.x[i][a] - lo[a]) / cell_m)));
      k |= SpreadBits3(c) << a;
    }
    key[i] = k;
  }
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return key[a] < key[b]; });
  auto permute = [&](auto& v) {
    std::remove_reference_t<decltype(v)> out;
    out.reserve(n);
    for (std::size_t i : order) out.push_back(v[i]);
    v.swap(out);
  };
  permute(p.x);
  permute(p.v);
  permute(p.w);
  permute(p.radius);
  permute(p.mass);
  permute(p.inv_mass);
  permute(p.inv_inertia);
}

void SaveParticles(const Particles& p, const std::string& path) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw std::runtime_error("cannot write bed file '" + tmp + "'");
    const std::uint64_t n = p.size();
    out.write(kBedFormat, 6);
    out.write(reinterpret_cast<const char*>(&n), sizeof(n));
    for (std::size_t i = 0; i < n; ++i) {
      const double rec[11] = {p.x[i].x(), p.x[i].y(), p.x[i].z(), p.v[i].x(),  p.v[i].y(), p.v[i].z(),
                              p.w[i].x(), p.w[i].y(), p.w[i].z(), p.radius[i], p.mass[i]};
      out.write(reinterpret_cast<const char*>(rec), sizeof(rec));
    }
    if (!out) throw std::runtime_error("cannot write bed file '" + tmp + "'");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot move bed file to '" + path + "'");
}

Particles LoadParticles(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read bed file '" + path + "'");
  char magic[6];
  std::uint64_t n = 0;
  in.read(magic, 6);
  in.read(reinterpret_cast<char*>(&n), sizeof(n));
  if (!in || std::string(magic, 6) != kBedFormat || n > 2000000000ULL) {
    throw std::runtime_error("'" + path + "' is not a granular_hopper bed file");
  }
  Particles p;
  p.Reserve(n);
  for (std::uint64_t i = 0; i < n; ++i) {
    double rec[11];
    in.read(reinterpret_cast<char*>(rec), sizeof(rec));
    if (!in) throw std::runtime_error("bed file '" + path + "' is truncated at grain " + std::to_string(i));
    const double r = rec[9], m = rec[10];
    p.x.emplace_back(rec[0], rec[1], rec[2]);
    p.v.emplace_back(rec[3], rec[4], rec[5]);
    p.w.emplace_back(rec[6], rec[7], rec[8]);
    p.radius.push_back(r);
    p.mass.push_back(m);
    p.inv_mass.push_back(1.0 / m);
    p.inv_inertia.push_back(1.0 / (0.4 * m * r * r));
  }
  return p;
}

std::string BedKey(const BedSpec& spec, const BedEngine& engine) {
  if (engine.builtin()) return spec.CacheKey();
  // The built-in engine's thread count does not shape another engine's bed; its name (and rank count) does.
  BedSpec s = spec;
  s.threads = 1;
  return s.CacheKey() + "engine=" + engine.name + ";";
}

Particles PrepareBedCached(const BedSpec& spec, const std::string& cache_dir, const BedProgress& progress,
                           BedStats* stats, bool* from_cache, const Checkpointing& checkpoint,
                           const BedEngine& engine) {
  if (from_cache) *from_cache = false;
  auto prepare = [&] {
    if (engine.builtin()) return PrepareBed(spec, progress, stats, checkpoint);
    Particles p = engine.prepare(spec, progress);
    if (stats) *stats = MeasureBed(p, BedContainer(spec));
    return p;
  };
  if (cache_dir.empty()) return prepare();
  const std::string key = BedKey(spec, engine);
  char name[64];
  std::snprintf(name, sizeof(name), "/bed_%016llx.bin", static_cast<unsigned long long>(Fnv1a(key)));
  const std::string path = cache_dir + name;
  struct stat st;
  if (::stat(path.c_str(), &st) == 0) {
    Particles p = LoadParticles(path);
    if (stats) *stats = MeasureBed(p, BedContainer(spec));
    if (from_cache) *from_cache = true;
    return p;
  }
  Particles p = prepare();
  // mkdir -p, one level at a time.
  for (std::size_t pos = 1; pos != std::string::npos;) {
    pos = cache_dir.find('/', pos + 1);
    ::mkdir(cache_dir.substr(0, pos).c_str(), 0755);
  }
  SaveParticles(p, path);
  std::ofstream(path + ".key") << key << "\n";
  return p;
}

}  // namespace granular_hopper::dem
