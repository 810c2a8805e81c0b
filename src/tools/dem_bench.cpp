// dem_bench: DEM throughput on the plate-intrusion workload (90 deg kick, first --steps steps of the drive) for
// several bed sizes and thread counts, plus memory per grain. With --export DIR it also writes each prepared
// bed, with the plate, as a LAMMPS data file so scripts/bench_dem can run the same scenario in LAMMPS.
// With --curve FILE it then runs the whole kick (to t_end) on the first bed with the last thread count and writes
// the plate's travel along the axis every 100 steps (t_s,depth_m), to compare with LAMMPS' on the same deck.
//   dem_bench [--sizes 10000,40000,160000] [--threads 1,2] [--steps 2000] [--reps 3] [--export DIR] [--curve FILE]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/dem/contact_laws.h"
#include "granular_hopper/dem/dem_plate.h"

namespace {

using namespace granular_hopper;

constexpr const char* kUsage =
    "dem_bench [--sizes 10000,40000,160000] [--threads 1,2] [--steps 2000] [--reps 3] [--export DIR] "
    "[--curve FILE] [--cache DIR]";

std::vector<double> List(const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  for (std::string tok; std::getline(ss, tok, ',');) out.push_back(std::atof(tok.c_str()));
  return out;
}

// The scenario of config/dem_quick.yaml (r = 3 mm, the anchor's grains), in a box whose floor area grows with N
// so that the bed depth stays that of the 40k bed (10k: the anchor's shallower 300 x 150 bed).
dem::DemPlateConfig Scenario(std::int64_t n, int threads, const std::string& cache) {
  dem::DemPlateConfig c;
  c.bed.grain.radius_m = 3e-3;
  c.bed.packing_friction = 0.55;
  c.bed.count = n;
  c.bed.threads = 2;  // the same prepared bed for every thread count
  const double scale = n <= 10000 ? 1.0 : std::sqrt(static_cast<double>(n) / 40000.0);
  c.bed.box_size_m = dem::Vec3(0.30 * scale, 0.15 * scale, n <= 10000 ? 0.12 : 0.22);
  c.cache_dir = cache;
  c.threads = threads;
  return c;
}

// The restitution to give LAMMPS' `damping tsuji`, whose polynomial fit of alpha(e) differs from the exact
// alpha this project uses, so that both engines apply the same damping coefficient.
double LammpsRestitution(double alpha) {
  auto poly = [](double e) {
    return 1.2728 - 4.2783 * e + 11.087 * e * e - 22.348 * std::pow(e, 3) + 27.467 * std::pow(e, 4) -
           18.022 * std::pow(e, 5) + 4.8218 * std::pow(e, 6);
  };
  double lo = 1e-3, hi = 1.0;  // poly falls from 1.27 to ~0 over (0, 1]
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (poly(mid) > alpha ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

void WriteLammpsDeck(const dem::DemPlateConfig& c, std::size_t plate_spheres, double plate_z0,
                     const std::string& data_file, const std::string& path) {
  const dem::GrainSpec& g = c.bed.grain;
  const double e = LammpsRestitution(dem::RestitutionDamping::AlphaForRestitution(g.restitution));
  char law[512];
  auto model = [&](double mu) {
    std::snprintf(law, sizeof(law),
                  "hertz/material %.9g %.9g %.9g tangential mindlin NULL 1.0 %.9g rolling sds %.9g %.9g %.9g "
                  "damping tsuji limit_damping",
                  g.youngs_modulus_Pa, e, g.poisson_ratio, mu, g.rolling_stiffness_N_per_m, g.rolling_damping_Ns_per_m,
                  g.rolling_friction);
    return std::string(law);
  };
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
    << "neighbor " << 0.3 * g.radius_m << " bin\nneigh_modify delay 0 every 1 check yes exclude type 2 2\n"
    << "pair_style granular\n"
    << "pair_coeff 1 1 " << model(g.friction) << "\n"
    << "pair_coeff 1 2 " << model(c.plate_friction) << "\n"
    << "pair_coeff 2 2 " << model(g.friction) << "\n"
    << "group bed type 1\ngroup plate type 2\n"
    << "fix g all gravity " << c.bed.gravity_mps2 << " vector 0 0 -1\n"
    << "fix wx bed wall/gran granular " << model(g.wall_friction) << " xplane 0 " << c.bed.box_size_m.x() << "\n"
    << "fix wy bed wall/gran granular " << model(g.wall_friction) << " yplane 0 " << c.bed.box_size_m.y() << "\n"
    << "fix wz bed wall/gran granular " << model(g.wall_friction) << " zplane 0 NULL\n"
    << "fix int bed nve/sphere\n"
    << "# The plate: one rigid body free only along z (the 90 deg axis), driven by F(t) = 500 sin(pi t / 0.1).\n"
    << "fix body plate rigid/nve single force * off off on torque * off off off\n"
    << "variable fz equal -500.0*sin(PI*elapsed*dt/0.1)/" << plate_spheres << "\n"
    << "fix drive plate addforce 0.0 0.0 v_fz\n"
    << "timestep " << c.TimeStep() << "\n"
    << "thermo 500\n"
    << "# The plate's travel along the axis (down), every 100 steps, for the depth-curve comparison.\n"
    << "variable curve index plate_depth.csv\n"
    << "variable z0 equal " << plate_z0 << "\n"
    << "variable t equal elapsed*dt\nvariable depth equal v_z0-xcm(plate,z)\n"
    << "fix curve all print 100 \"${t},${depth}\" file ${curve} screen no title \"t_s,depth_m\"\n"
    << "run ${steps}\n";
}

void ExportLammps(const dem::DemPlate& plate, const std::string& path) {
  // Grains are type 1; the plate is a grid of type-2 spheres on its faces (LAMMPS has no force-driven box).
  const dem::Particles& p = plate.world().particles();
  const dem::Plate& pl = plate.world().plate();
  const double rp = 0.0015;
  std::vector<dem::Vec3> plate_spheres;
  const dem::Vec3 lo = pl.center - pl.half_extents, hi = pl.center + pl.half_extents;
  for (double x = lo.x() + rp; x <= hi.x() - rp + 1e-12; x += 2 * rp)
    for (double y = lo.y() + rp; y <= hi.y() - rp + 1e-12; y += 2 * rp)
      for (double z = lo.z() + rp; z <= hi.z() - rp + 1e-12; z += 2 * rp) plate_spheres.emplace_back(x, y, z);
  const dem::Vec3 box = plate.config().bed.box_size_m;
  std::ofstream f(path);
  f.precision(12);
  f << "granular_hopper bed for LAMMPS (grains type 1, plate spheres type 2)\n\n"
    << p.size() + plate_spheres.size() << " atoms\n2 atom types\n\n"
    << -0.01 << " " << box.x() + 0.01 << " xlo xhi\n"
    << -0.01 << " " << box.y() + 0.01 << " ylo yhi\n"
    << -0.01 << " " << 2.0 * box.z() << " zlo zhi\n\nAtoms # sphere\n\n";
  const double rho = plate.config().bed.grain.density_kg_m3;
  std::size_t id = 1;
  for (std::size_t i = 0; i < p.size(); ++i) {
    f << id++ << " 1 " << 2 * p.radius[i] << " " << rho << " " << p.x[i].x() << " " << p.x[i].y() << " " << p.x[i].z()
      << "\n";
  }
  const double sphere_volume = 4.0 / 3.0 * 3.14159265358979323846 * rp * rp * rp;
  const double plate_rho = pl.mass_kg / (static_cast<double>(plate_spheres.size()) * sphere_volume);
  for (const auto& x : plate_spheres)
    f << id++ << " 2 " << 2 * rp << " " << plate_rho << " " << x.x() << " " << x.y() << " " << x.z() << "\n";
  std::fprintf(stderr, "  exported %s: %zu grains, %zu plate spheres\n", path.c_str(), p.size(), plate_spheres.size());
  dem::Vec3 centroid = dem::Vec3::Zero();
  for (const auto& x : plate_spheres) centroid += x;
  centroid /= static_cast<double>(plate_spheres.size());
  WriteLammpsDeck(plate.config(), plate_spheres.size(), centroid.z(), path, path.substr(0, path.size() - 5) + ".in");
}

// The whole 90 deg kick (to t_end) on a prepared plate, as the LAMMPS deck runs it: travel every 100 steps.
void WriteDepthCurve(dem::DemPlate& plate, const std::string& path) {
  const auto profile = core::PaperProfile(core::DegToRad(90.0));
  const double dt = plate.config().TimeStep();
  plate.Reset(profile.angle_rad());
  std::ofstream out(path);
  if (!out) throw core::InvalidArgument("dem_bench: cannot write --curve " + path);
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

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> sizes{10000, 40000, 160000}, threads{1, 2};
  int steps = 2000, reps = 3;
  std::string export_dir, curve_file;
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
    else {
      std::fprintf(stderr, "dem_bench: unknown argument %s\nusage: %s\n", a.c_str(), kUsage);
      return 2;
    }
  }
  try {
    std::printf("engine,N_bed,threads,rep,steps,dt,loop_s,particle_steps_per_s,bytes_per_particle\n");
    for (double n : sizes) {
      for (double t : threads) {
        dem::DemPlateConfig c = Scenario(static_cast<std::int64_t>(n), static_cast<int>(t), cache);
        const auto prep0 = std::chrono::steady_clock::now();
        dem::DemPlate plate(c, nullptr);
        const double prep_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - prep0).count();
        if (!plate.bed_from_cache()) std::fprintf(stderr, "  prepared the %g bed in %.0f s\n", n, prep_s);
        if (!export_dir.empty() && t == threads.front()) {
          char name[64];
          std::snprintf(name, sizeof(name), "/bed_%g.data", n);
          ExportLammps(plate, export_dir + name);
        }
        const auto profile = core::PaperProfile(core::DegToRad(90.0));
        for (int r = 1; r <= reps; ++r) {
          plate.Reset(profile.angle_rad());
          const auto t0 = std::chrono::steady_clock::now();
          for (int s = 0; s < steps; ++s) plate.Step(profile.Force(s * c.TimeStep()));
          const double loop = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          std::printf("granular_hopper,%g,%g,%d,%d,%.4g,%.4f,%.4g,%.0f\n", n, t, r, steps, c.TimeStep(), loop,
                      n * steps / loop, plate.world().BytesPerParticle());
          std::fflush(stdout);
        }
        // The curve reuses this bed and its rested plate (first bed, last thread count).
        if (!curve_file.empty() && n == sizes.front() && t == threads.back()) WriteDepthCurve(plate, curve_file);
      }
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dem_bench: %s\n", e.what());
    return 1;
  }
}
