// dem_bench: DEM throughput on the plate-intrusion workload (90 deg kick, first --steps steps of the drive) for
// several bed sizes and thread counts, plus memory per grain. With --export DIR it also writes each prepared
// bed, with the plate, as a LAMMPS data file so scripts/bench_dem can run the same scenario in LAMMPS.
// With --curve FILE it then runs the whole kick (to t_end) on the first bed (or --curve-bed N) with the last thread
// count and writes
// the plate's travel along the axis every 100 steps (t_s,depth_m), to compare with LAMMPS' on the same deck.
// --lammps-plate picks how the exported deck represents the plate (flat, the default, or spheres; see LammpsPlate).
//   dem_bench [--sizes 10000,40000,160000] [--threads 1,2] [--steps 2000] [--reps 3] [--export DIR] [--curve FILE]
//             [--curve-bed N] [--cache DIR] [--lammps-plate flat|spheres] [--lammps CMD] [--tiled N,...]
//             [--relax STEPS]
// --lammps CMD runs LAMMPS on the exported deck right after each of our timed runs, with the same thread count as
// MPI ranks (CMD is run in the export directory with {deck} {ranks} {steps} {log} filled in), and prints its rows.
// --tiled N,... adds beds too big to prepare by the recipe in a benchmark's time (10^6 grains: hours): the 40k
// bed tiled k x k side by side (N = 40000 k^2, the box of --sizes N), relaxed for --relax steps (default 1000)
// with the production laws, then timed like the others with the last thread count only (ours; no LAMMPS deck).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/core/process.h"
#include "granular_hopper/dem/contact_laws.h"
#include "granular_hopper/dem/dem_plate.h"
#include "granular_hopper/dem/lammps_engine.h"

namespace {

using namespace granular_hopper;

constexpr const char* kUsage =
    "dem_bench [--sizes 10000,40000,160000] [--threads 1,2] [--steps 2000] [--reps 3] [--export DIR] "
    "[--curve FILE] [--curve-bed N] [--cache DIR] [--lammps-plate flat|spheres] [--lammps CMD] [--tiled N,...] "
    "[--relax STEPS]";

std::vector<double> List(const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  for (std::string tok; std::getline(ss, tok, ',');) out.push_back(std::atof(tok.c_str()));
  return out;
}

// The bed whose box and depth the others scale from (the anchor's n40k); tiles of it fill the bigger boxes exactly.
constexpr std::int64_t kReferenceGrains = 40000;

// The scenario of config/dem_quick.yaml (r = 3 mm, the anchor's grains), in a box whose floor area grows with N
// so that the bed depth stays that of the 40k bed (10k: the anchor's shallower 300 x 150 bed).
dem::DemPlateConfig Scenario(std::int64_t n, int threads, const std::string& cache) {
  dem::DemPlateConfig c;
  c.bed.grain.radius_m = 3e-3;
  c.bed.packing_friction = 0.55;
  c.bed.count = n;
  c.bed.threads = 2;  // the same prepared bed for every thread count
  const double scale = n <= 10000 ? 1.0 : std::sqrt(static_cast<double>(n) / kReferenceGrains);
  c.bed.box_size_m = dem::Vec3(0.30 * scale, 0.15 * scale, n <= 10000 ? 0.12 : 0.22);
  c.cache_dir = cache;
  c.threads = threads;
  return c;
}

// The bed of Scenario(n) made by tiling the 40k bed k x k (n = 40000 k^2) and relaxing it for `relax` steps.
std::unique_ptr<dem::DemPlate> TiledPlate(std::int64_t n, int threads, const std::string& cache, int relax) {
  const int k = static_cast<int>(std::llround(std::sqrt(static_cast<double>(n) / kReferenceGrains)));
  if (k < 2 || kReferenceGrains * k * k != n) {
    throw core::InvalidArgument("--tiled " + std::to_string(n) + ": expected 40000 k^2 grains for k >= 2 (k x k " +
                                "copies of the 40k bed), e.g. 160000 or 1000000");
  }
  const dem::DemPlateConfig base = Scenario(kReferenceGrains, threads, cache);
  bool from_cache = false;
  const dem::Particles one = dem::PrepareSortedBed(base, nullptr, nullptr, &from_cache);
  dem::DemPlateConfig c = Scenario(n, threads, "");
  c.bed.count = n;
  const auto t0 = std::chrono::steady_clock::now();
  auto world = dem::MakeBedWorld(c, dem::TileBed(one, base.bed.box_size_m, k, k));
  world->Run(relax);
  dem::Particles bed = world->particles();
  for (auto& v : bed.v) v.setZero();
  for (auto& w : bed.w) w.setZero();
  std::fprintf(stderr, "  %lld grains: the 40k bed (%s) tiled %d x %d, relaxed %d steps (%.0f s)\n",
               static_cast<long long>(n), from_cache ? "from the cache" : "prepared", k, k, relax,
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return std::make_unique<dem::DemPlate>(c, std::move(bed));
}

// How the plate appears in the LAMMPS deck. LAMMPS has no force-driven box, so either
//  - kFlat: a block region whose faces are granular walls (fix wall/gran/region), moved each step to follow a
//    proxy particle that carries the plate's mass and integrates F(t) - M g - (force of the plate on the bed);
//    that force is what the bed feels beyond its gravity and container walls. Same flat faces as ours; or
//  - kSpheres: a rigid body of touching r = 1.5 mm spheres (the reference anchor's way): bumpy faces, rounded
//    edges and a smaller footprint, which is a different plate.
enum class LammpsPlate { kFlat, kSpheres };

struct LammpsPlateExport {
  LammpsPlate kind = LammpsPlate::kFlat;
  std::size_t atoms = 1;                      // type-2 atoms: the proxy, or the plate's spheres
  dem::Vec3 lo = dem::Vec3::Zero(), hi = lo;  // kFlat: the plate's faces
  double z0 = 0.0;                            // height of the plate's tracked point at the start
};

void WriteLammpsDeck(const dem::DemPlateConfig& c, const LammpsPlateExport& plate, const std::string& data_file,
                     const std::string& path) {
  const dem::GrainSpec& g = c.bed.grain;
  const double e = dem::LammpsRestitution(dem::RestitutionDamping::AlphaForRestitution(g.restitution));
  const auto profile = core::PaperProfile(core::DegToRad(90.0));
  const double gz = c.bed.gravity_mps2;
  const bool flat = plate.kind == LammpsPlate::kFlat;
  auto model = [&](double mu) { return dem::LammpsGranularModel(g, mu); };
  // With a flat plate the container walls report their per-grain forces (`contacts`) for the plate's balance.
  const std::string report = flat ? " contacts" : "";
  std::ofstream f(path);
  f.precision(12);
  f << "# Written by granular_hopper dem_bench: the same bed, contact laws, step and 90 deg kick as its own run.\n"
    << "# restitution " << g.restitution << " -> " << e << " so that LAMMPS' Tsuji polynomial gives the same alpha.\n"
    << "variable steps index 2000\n"
    << "units si\natom_style sphere\natom_modify map array\nboundary f f f\nnewton on\ncomm_modify vel yes\n"
    // Split the box along x only, as the anchor does: the bed fills only the bottom of the tall box.
    << "processors * 1 1\n"
    // The deck runs next to its data file (scripts/bench_dem runs LAMMPS in that directory).
    << "read_data " << data_file.substr(data_file.find_last_of('/') + 1) << "\n"
    << "neighbor " << dem::kDefaultSkinFraction * g.radius_m << " bin\nneigh_modify delay 0 every 1 check yes "
    << (flat ? "exclude type 1 2 exclude type 2 2" : "exclude type 2 2") << "\n"
    << "pair_style granular\n"
    << "pair_coeff 1 1 " << model(g.friction) << "\n"
    << "pair_coeff 1 2 " << model(c.plate_friction) << "\n"
    << "pair_coeff 2 2 " << model(g.friction) << "\n"
    << "group bed type 1\ngroup plate type 2\n"
    << "fix g " << (flat ? "bed" : "all") << " gravity " << gz << " vector 0 0 -1\n"
    << "fix wx bed wall/gran granular " << model(g.wall_friction) << " xplane 0 " << c.bed.box_size_m.x() << report
    << "\n"
    << "fix wy bed wall/gran granular " << model(g.wall_friction) << " yplane 0 " << c.bed.box_size_m.y() << report
    << "\n"
    << "fix wz bed wall/gran granular " << model(g.wall_friction) << " zplane 0 NULL" << report << "\n"
    << "fix int bed nve/sphere\n"
    << "variable z0 equal " << plate.z0 << "\n"
    << "variable t equal elapsed*dt\n";
  char drive[128];
  std::snprintf(drive, sizeof(drive), "-%.9g*sin(PI*v_t/%.9g)", profile.f_max_N(), profile.t_end_s());
  if (flat) {
    f << "# The plate: a flat box free only along z (the 90 deg axis), driven by F(t) = Fmax sin(pi t / t_end).\n"
      << "# Its faces are a granular-wall region that follows the proxy particle (type 2, the plate's mass).\n"
      << "variable dz equal xcm(plate,z)-v_z0\n"
      << "region slab block " << plate.lo.x() << " " << plate.hi.x() << " " << plate.lo.y() << " " << plate.hi.y()
      << " " << plate.lo.z() << " " << plate.hi.z() << " side out move NULL NULL v_dz units box\n"
      << "fix pw bed wall/gran/region granular " << model(c.plate_friction) << " region slab\n"
      << "fix pint plate nve\n"
      // Grain-grain forces cancel in the sum, so what the bed feels beyond gravity and the walls is the plate.
      << "compute fb bed reduce sum fz\n"
      << "compute fw bed reduce sum f_wx[4] f_wy[4] f_wz[4]\n"
      << "variable mbed equal mass(bed)\n"
      << "variable fpg equal c_fb+v_mbed*" << gz << "-c_fw[1]-c_fw[2]-c_fw[3]\n"
      << "variable fz equal " << drive << "-" << c.plate_mass_kg << "*" << gz
      << "-v_fpg\n"
      // Defined after the walls, so it sees this step's complete grain forces.
      << "fix drive plate addforce 0.0 0.0 v_fz\n";
  } else {
    f << "# The plate: one rigid body of spheres free only along z (the 90 deg axis), driven by F(t).\n"
      << "fix body plate rigid/nve single force * off off on torque * off off off\n"
      << "variable fz equal (" << drive << ")/" << plate.atoms << "\n"
      << "fix drive plate addforce 0.0 0.0 v_fz\n";
  }
  f << "timestep " << c.TimeStep() << "\n"
    << "thermo 500\n"
    << "# The plate's travel along the axis (down), every 100 steps, for the depth-curve comparison.\n"
    << "variable curve index plate_depth.csv\n"
    << "variable depth equal v_z0-xcm(plate,z)\n"
    << "fix curve all print 100 \"${t},${depth}\" file ${curve} screen no title \"t_s,depth_m\"\n"
    << "run ${steps}\n";
}

void ExportLammps(const dem::DemPlate& plate, LammpsPlate kind, const std::string& path) {
  // Grains are type 1; the plate is type 2: its proxy particle (kFlat) or the spheres on a grid (kSpheres).
  const dem::Particles& p = plate.world().particles();
  const dem::Plate& pl = plate.world().plate();
  LammpsPlateExport ex;
  ex.kind = kind;
  ex.lo = pl.center - pl.half_extents;
  ex.hi = pl.center + pl.half_extents;
  // Radius of the type-2 atoms [m]: the proxy is small and interacts with nothing; the anchor's plate spheres.
  const double rp = kind == LammpsPlate::kFlat ? 0.0005 : 0.0015;
  std::vector<dem::Vec3> plate_atoms;
  if (kind == LammpsPlate::kFlat) {
    plate_atoms.push_back(pl.center);
  } else {
    for (double x = ex.lo.x() + rp; x <= ex.hi.x() - rp + 1e-12; x += 2 * rp)
      for (double y = ex.lo.y() + rp; y <= ex.hi.y() - rp + 1e-12; y += 2 * rp)
        for (double z = ex.lo.z() + rp; z <= ex.hi.z() - rp + 1e-12; z += 2 * rp) plate_atoms.emplace_back(x, y, z);
  }
  ex.atoms = plate_atoms.size();
  const dem::Vec3 box = plate.config().bed.box_size_m;
  std::ofstream f(path);
  f.precision(12);
  f << "granular_hopper bed for LAMMPS (grains type 1, plate type 2)\n\n"
    << p.size() + plate_atoms.size() << " atoms\n2 atom types\n\n"
    << -0.01 << " " << box.x() + 0.01 << " xlo xhi\n"
    << -0.01 << " " << box.y() + 0.01 << " ylo yhi\n"
    << -0.01 << " " << 2.0 * box.z() << " zlo zhi\n\nAtoms # sphere\n\n";
  const double rho = plate.config().bed.grain.density_kg_m3;
  std::size_t id = 1;
  for (std::size_t i = 0; i < p.size(); ++i) {
    f << id++ << " 1 " << 2 * p.radius[i] << " " << rho << " " << p.x[i].x() << " " << p.x[i].y() << " " << p.x[i].z()
      << "\n";
  }
  // The type-2 atoms together carry the plate's mass.
  const double plate_rho = pl.mass_kg / (static_cast<double>(plate_atoms.size()) * dem::SphereVolume(rp));
  for (const auto& x : plate_atoms)
    f << id++ << " 2 " << 2 * rp << " " << plate_rho << " " << x.x() << " " << x.y() << " " << x.z() << "\n";
  std::fprintf(stderr, "  exported %s: %zu grains, plate as %s\n", path.c_str(), p.size(),
               kind == LammpsPlate::kFlat ? "a flat wall region" : (std::to_string(ex.atoms) + " spheres").c_str());
  dem::Vec3 centroid = dem::Vec3::Zero();
  for (const auto& x : plate_atoms) centroid += x;
  ex.z0 = centroid.z() / static_cast<double>(plate_atoms.size());
  WriteLammpsDeck(plate.config(), ex, path, path.substr(0, path.size() - 5) + ".in");
}

// The whole 90 deg kick (to t_end) on a prepared plate, as the LAMMPS deck runs it: travel every 100 steps.
void WriteDepthCurve(dem::DemPlate& plate, const std::string& path) {
  const auto profile = core::PaperProfile(core::DegToRad(90.0));
  const double dt = plate.config().TimeStep();
  plate.Reset(profile.angle_rad());
  std::ofstream out(path);
  if (!out) throw core::InvalidArgument("cannot write --curve " + path);
  out << "t_s,depth_m\n";
  out.precision(9);
  const std::int64_t steps_to_end = std::llround(profile.t_end_s() / dt);
  for (std::int64_t s = 0; s <= steps_to_end; ++s) {
    if (s % 100 == 0) out << s * dt << "," << plate.State().s_axis_m << "\n";
    if (s % 2000 == 0)
      std::fprintf(stderr, "  depth curve: step %lld of %lld\n", static_cast<long long>(s),
                   static_cast<long long>(steps_to_end));
    if (s < steps_to_end) plate.Step(profile.Force(s * dt));
  }
  std::fprintf(stderr, "  wrote %s (%lld steps)\n", path.c_str(), static_cast<long long>(steps_to_end));
}

// Runs LAMMPS on the exported deck of `n` grains with `ranks` MPI ranks: the command template, run in the export
// directory, with {deck} {ranks} {steps} {log} replaced. Returns the loop time LAMMPS reports.
double RunLammps(const std::string& tmpl, const std::string& dir, std::int64_t n, int ranks, int steps, int rep) {
  const std::string deck = "bed_" + std::to_string(n) + ".in";
  const std::string log =
      "lammps_" + std::to_string(n) + "_np" + std::to_string(ranks) + "_" + std::to_string(rep) + ".log";
  // The template's words, each with its placeholders filled in, run as an argument vector (no shell).
  std::vector<std::string> argv = core::SplitWords(tmpl);
  std::string shown;
  for (std::string& word : argv) {
    for (const auto& [key, value] : {std::pair<std::string, std::string>{"{deck}", deck},
                                     {"{ranks}", std::to_string(ranks)},
                                     {"{steps}", std::to_string(steps)},
                                     {"{log}", log}}) {
      for (std::size_t at; (at = word.find(key)) != std::string::npos;) word.replace(at, key.size(), value);
    }
    shown += (shown.empty() ? "" : " ") + word;
  }
  if (core::RunProgram(argv, dir) != 0) throw core::SimulationError("LAMMPS failed: " + shown + " (in " + dir + ")");
  std::ifstream in(dir + "/" + log);
  double loop = -1.0;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("Loop time of ", 0) == 0) loop = std::atof(line.c_str() + 13);
  }
  if (!(loop > 0.0)) throw core::SimulationError("no 'Loop time of' in " + dir + "/" + log);
  return loop;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> sizes{10000, 40000, 160000}, threads{1, 2}, tiled;
  int steps = 2000, reps = 3, relax = 1000;
  std::string export_dir, curve_file, lammps_cmd;
  std::int64_t curve_bed = 0;  // grains of the bed the curve runs on; 0: the first of --sizes
  LammpsPlate lammps_plate = LammpsPlate::kFlat;
  std::string cache = std::string(std::getenv("HOME") ? std::getenv("HOME") : "/tmp") + "/.cache/granular_hopper/beds";
  for (int i = 1; i < argc; i += 2) {
    const std::string a = argv[i];
    if (i + 1 == argc) {
      std::fprintf(stderr, "dem_bench: %s needs a value\nusage: %s\n", a.c_str(), kUsage);
      return 2;
    }
    const std::string v = argv[i + 1];
    if (a == "--sizes")
      sizes = List(v);
    else if (a == "--threads")
      threads = List(v);
    else if (a == "--steps")
      steps = std::atoi(v.c_str());
    else if (a == "--reps")
      reps = std::atoi(v.c_str());
    else if (a == "--export")
      export_dir = v;
    else if (a == "--cache")
      cache = v;
    else if (a == "--curve")
      curve_file = v;
    else if (a == "--lammps")
      lammps_cmd = v;
    else if (a == "--tiled")
      tiled = List(v);
    else if (a == "--relax") {
      relax = std::atoi(v.c_str());
      if (relax < 0 || v.find_first_not_of("0123456789") != std::string::npos) {
        std::fprintf(stderr, "dem_bench: --relax %s: expected a whole number of steps\nusage: %s\n", v.c_str(), kUsage);
        return 2;
      }
    } else if (a == "--curve-bed")
      curve_bed = std::atoll(v.c_str());
    else if (a == "--lammps-plate") {
      if (v != "flat" && v != "spheres") {
        std::fprintf(stderr, "dem_bench: --lammps-plate %s: expected flat or spheres\nusage: %s\n", v.c_str(), kUsage);
        return 2;
      }
      lammps_plate = v == "flat" ? LammpsPlate::kFlat : LammpsPlate::kSpheres;
    } else {
      std::fprintf(stderr, "dem_bench: unknown argument %s\nusage: %s\n", a.c_str(), kUsage);
      return 2;
    }
  }
  try {
    if (!lammps_cmd.empty() && export_dir.empty()) throw core::InvalidArgument("--lammps needs --export DIR");
    if (curve_bed > 0 && std::find(sizes.begin(), sizes.end(), static_cast<double>(curve_bed)) == sizes.end())
      throw core::InvalidArgument("--curve-bed " + std::to_string(curve_bed) + " is not in --sizes");
    std::printf("engine,N_bed,threads,rep,steps,dt,loop_s,particle_steps_per_s,bytes_per_particle\n");
    // Every bed and rested plate first, then the timed runs round-robin (rep by rep, each case, ours then
    // LAMMPS): this VM's speed drifts over minutes, and interleaving spreads the drift over every figure alike.
    struct Case {
      std::int64_t n;
      int threads;
      std::unique_ptr<dem::DemPlate> plate;
      bool tiled = false;  // no LAMMPS deck
    };
    std::vector<Case> cases;
    const auto profile = core::PaperProfile(core::DegToRad(90.0));
    for (double n : sizes) {
      for (double t : threads) {
        const dem::DemPlateConfig c = Scenario(static_cast<std::int64_t>(n), static_cast<int>(t), cache);
        const auto prep0 = std::chrono::steady_clock::now();
        auto plate = std::make_unique<dem::DemPlate>(c, nullptr);
        plate->Reset(profile.angle_rad());  // rests the plate on the bed once
        const double prep_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - prep0).count();
        std::fprintf(stderr, "  %g grains, %g threads: bed %s, plate rested (%.0f s)\n", n, t,
                     plate->bed_from_cache() ? "from the cache" : "prepared", prep_s);
        if (!export_dir.empty() && t == threads.back()) {  // the case the curve runs on: the same start
          char name[64];
          std::snprintf(name, sizeof(name), "/bed_%g.data", n);
          ExportLammps(*plate, lammps_plate, export_dir + name);
        }
        cases.push_back(Case{static_cast<std::int64_t>(n), static_cast<int>(t), std::move(plate), false});
      }
    }
    for (double n : tiled) {
      const int t = static_cast<int>(threads.back());
      auto plate = TiledPlate(static_cast<std::int64_t>(n), t, cache, relax);
      plate->Reset(profile.angle_rad());
      cases.push_back(Case{static_cast<std::int64_t>(n), t, std::move(plate), true});
    }
    for (int r = 1; r <= reps; ++r) {
      for (Case& k : cases) {
        dem::DemPlate& plate = *k.plate;
        const double dt = plate.config().TimeStep();
        plate.Reset(profile.angle_rad());
        const auto t0 = std::chrono::steady_clock::now();
        for (int s = 0; s < steps; ++s) plate.Step(profile.Force(s * dt));
        const double loop = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::printf("granular_hopper,%lld,%d,%d,%d,%.4g,%.4f,%.4g,%.0f\n", static_cast<long long>(k.n), k.threads, r,
                    steps, dt, loop, static_cast<double>(k.n) * steps / loop, plate.world().BytesPerParticle());
        std::fflush(stdout);
        if (!lammps_cmd.empty() && !k.tiled) {
          const double lloop = RunLammps(lammps_cmd, export_dir, k.n, k.threads, steps, r);
          std::printf("lammps,%lld,%d,%d,%d,%.4g,%.4f,%.4g,\n", static_cast<long long>(k.n), k.threads, r, steps, dt,
                      lloop, static_cast<double>(k.n) * steps / lloop);
          std::fflush(stdout);
        }
      }
    }
    // The curve reuses a rested plate: the --curve-bed bed (default the first), the last thread count.
    if (!curve_file.empty()) {
      const std::int64_t bed = curve_bed > 0 ? curve_bed : cases.front().n;
      Case* pick = nullptr;
      for (Case& k : cases) {
        if (k.n == bed && k.threads == static_cast<int>(threads.back())) pick = &k;
      }
      WriteDepthCurve(*pick->plate, curve_file);  // found: --curve-bed was checked against --sizes
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dem_bench: %s\n", e.what());
    return 1;
  }
}
