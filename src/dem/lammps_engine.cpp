#include "granular_hopper/dem/lammps_engine.h"

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/hop_metrics.h"
#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/core/process.h"
#include "granular_hopper/core/stop.h"
#include "granular_hopper/dem/contact_laws.h"
#include "granular_hopper/dem/probes.h"

namespace granular_hopper::dem {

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

std::string LammpsGranularModel(const GrainSpec& g, double friction) {
  const double e = LammpsRestitution(RestitutionDamping::AlphaForRestitution(g.restitution));
  char law[512];
  std::snprintf(law, sizeof(law),
                "hertz/material %.12g %.12g %.12g tangential mindlin NULL 1.0 %.12g rolling sds %.12g %.12g %.12g "
                "damping tsuji limit_damping",
                g.youngs_modulus_Pa, e, g.poisson_ratio, friction, g.rolling_stiffness_N_per_m,
                g.rolling_damping_Ns_per_m, g.rolling_friction);
  return law;
}

const std::vector<std::pair<const char*, const char*>>& LammpsGrainFieldUse() {
  static const std::vector<std::pair<const char*, const char*>> use{
      {"radius", "data file: each grain's diameter"},
      {"radius_spread", "data file: each grain's diameter"},
      {"density", "data file: each grain's density"},
      {"youngs_modulus", "hertz/material E"},
      {"poisson_ratio", "hertz/material nu"},
      {"restitution", "hertz/material e (through LammpsRestitution)"},
      {"friction", "pair_coeff 1 1: tangential mindlin mu"},
      {"wall_friction", "fix wall/gran (container): tangential mindlin mu"},
      {"rolling_friction", "rolling sds mu_r"},
      {"rolling_stiffness", "rolling sds k_r"},
      {"rolling_damping", "rolling sds gamma_r"},
  };
  return use;
}

std::vector<std::string> LammpsArgv(const LammpsOptions& o, const std::string& deck, const std::string& log) {
  core::RequireIn("LAMMPS MPI ranks", o.ranks, core::Interval::Closed(1.0, 1e6), "");
  std::vector<std::string> argv = core::SplitWords(o.mpirun);
  for (std::string& word : argv) {
    for (std::size_t at; (at = word.find("{ranks}")) != std::string::npos;)
      word.replace(at, 7, std::to_string(o.ranks));
  }
  argv.insert(argv.end(), {o.lmp, "-nocite", "-in", deck, "-log", log});
  return argv;
}

std::string LammpsCommand(const LammpsOptions& o, const std::string& deck, const std::string& log) {
  const std::vector<std::string> argv = LammpsArgv(o, deck, log);
  std::string line;
  for (std::size_t i = 0; i + 4 < argv.size(); ++i) line += (line.empty() ? "" : " ") + argv[i];
  return line + " -in '" + deck + "' -log '" + log + "'";
}

void RequireLammps(const LammpsOptions& o) {
  const std::vector<std::string> launcher = core::SplitWords(o.mpirun);
  for (const std::string& program : {launcher.empty() ? std::string() : launcher.front(), o.lmp}) {
    if (program.empty()) continue;
    if (core::FindProgram(program).empty()) {
      throw core::InvalidArgument("the LAMMPS engine needs '" + program +
                                  "', which is not found (Debian: apt install lammps openmpi-bin, or scripts/setup)");
    }
  }
}

namespace {

// Runs deck in dir with the options' launcher, handing each line LAMMPS prints to on_line. LAMMPS runs in a process
// group of its own, so that a stop request (seen at its next line) ends the launcher and every rank, not only this
// process. Throws core::Interrupted on a stop request, std::runtime_error with the log's name and the output's tail if
// LAMMPS fails.
void RunLammps(const LammpsOptions& o, const std::string& dir, const std::string& deck, const std::string& what,
               const std::function<void(const char*)>& on_line) {
  const std::string cmd = LammpsCommand(o, deck, "log.lammps") + " (in " + dir + ")";
  core::Child child;
  try {
    child = core::StartProgram(LammpsArgv(o, deck, "log.lammps"), dir, /*capture=*/true, /*own_group=*/true);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("cannot start LAMMPS: ") + e.what() + ": " + cmd);
  }
  const pid_t pid = child.pid;
  FILE* out = ::fdopen(child.output_fd, "r");
  if (!out) {  // nobody would read LAMMPS' output: end it rather than let it block on a full pipe
    ::close(child.output_fd);
    ::kill(-pid, SIGTERM);
    core::WaitProgram(pid);
    throw std::runtime_error("cannot read LAMMPS' output: " + cmd);
  }
  char buf[4096];
  std::string tail;
  bool stopped = false;
  while (std::fgets(buf, sizeof(buf), out)) {
    tail += buf;  // the last 2000 characters, for the error message
    if (tail.size() > 2000) tail.erase(0, tail.size() - 2000);
    if (core::StopRequested() && !stopped) {
      ::kill(-pid, SIGTERM);
      stopped = true;
    }
    if (on_line && !stopped) on_line(buf);
  }
  std::fclose(out);
  const int rc = core::WaitProgram(pid);
  if (stopped || core::StopRequested()) throw core::Interrupted(what + " in LAMMPS interrupted");
  if (rc != 0) {
    throw std::runtime_error("LAMMPS failed: " + what + " (exit " + std::to_string(rc) + "; log " + dir +
                             "/log.lammps): " + tail);
  }
}

std::ofstream OpenOut(const std::string& path) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write '" + path + "'");
  f.precision(12);
  return f;
}

// LAMMPS' domain reaches this far [m] beyond the container's walls and floor.
constexpr double kDomainMarginM = 0.01;

// A data file's header (atom_style sphere) over the container of size box, up to zhi [m], and the grains as atoms
// 1..n of type 1 at full precision (the positions LAMMPS starts from are ours to the last bit it can read).
void WriteDataHeaderAndGrains(std::ofstream& f, const char* title, std::size_t atoms, int types, const Vec3& box,
                              double zhi, const Particles& p) {
  f << title << "\n\n"
    << atoms << " atoms\n"
    << types << " atom types\n\n"
    << -kDomainMarginM << " " << box.x() + kDomainMarginM << " xlo xhi\n"
    << -kDomainMarginM << " " << box.y() + kDomainMarginM << " ylo yhi\n"
    << -kDomainMarginM << " " << zhi << " zlo zhi\n\nAtoms # sphere\n\n";
  const std::streamsize precision = f.precision(17);
  for (std::size_t i = 0; i < p.size(); ++i) {
    f << i + 1 << " 1 " << 2.0 * p.radius[i] << " " << p.mass[i] / SphereVolume(p.radius[i]) << " " << p.x[i].x() << " "
      << p.x[i].y() << " " << p.x[i].z() << "\n";
  }
  f.precision(precision);
}

constexpr double kProxyRadiusM = 5e-4;  // the plate's proxy atom: it touches nothing (its pairs are excluded)
const char* const kData = "bed.data";
const char* const kDeck = "trial.in";
const char* const kSamples = "samples.csv";

// Faces in the order of core::PlateFace (bottom, top, front, back, left, right) as LAMMPS atom-style masks of a
// grain's plate contact: the face is the dominant direction from the contact point to the grain's centre, as
// BoxSphereContact picks it.
const char* const kFaceMask[kNumFaces] = {"v_az*(v_nz<0)",  "v_az*(v_nz>=0)", "v_ax*(v_nx>0)",
                                          "v_ax*(v_nx<=0)", "v_ay*(v_ny>0)",  "v_ay*(v_ny<=0)"};

}  // namespace

void WriteLammpsTrial(const DemPlateConfig& c, const DemWorld& world, const LammpsTrialDeck& d,
                      const std::string& dir) {
  const GrainSpec& g = c.bed.grain;
  const Particles& p = world.particles();
  const Plate& pl = world.plate();
  const Vec3 box = c.bed.box_size_m;
  if (d.profile.IsSampled())
    throw core::InvalidArgument("the LAMMPS engine drives the plate by a half-sine profile only");
  {
    std::ofstream f = OpenOut(dir + "/" + kData);
    // Tall enough for the plate above the bed: 5 cm [m] over its centre.
    WriteDataHeaderAndGrains(f, "granular_hopper rested bed for LAMMPS (grains type 1, the plate's proxy type 2)",
                             p.size() + 1, 2, box, std::max(2.0 * box.z(), pl.center.z() + 0.05), p);
    f << p.size() + 1 << " 2 " << 2.0 * kProxyRadiusM << " " << pl.mass_kg / SphereVolume(kProxyRadiusM) << " "
      << pl.center.x() << " " << pl.center.y() << " " << pl.center.z() << "\n\nVelocities\n\n";
    for (std::size_t i = 0; i < p.size(); ++i) {
      f << i + 1 << " " << p.v[i].x() << " " << p.v[i].y() << " " << p.v[i].z() << " " << p.w[i].x() << " "
        << p.w[i].y() << " " << p.w[i].z() << "\n";
    }
    f << p.size() + 1 << " 0 0 0 0 0 0\n";
    if (!f) throw std::runtime_error("cannot write '" + dir + "/" + kData + "'");
  }
  const double th = core::DegToRad(d.angle_deg), ca = std::cos(th), sa = std::sin(th);
  const double gz = c.bed.gravity_mps2;
  const Vec3 lo = pl.center - pl.half_extents, hi = pl.center + pl.half_extents;
  const double reach = c.added_mass_reach_m;
  std::ofstream f = OpenOut(dir + "/" + kDeck);
  f << "# Written by granular_hopper (dem_sweep --engine lammps): one intrusion at " << d.angle_deg
    << " deg from the plate resting on the bed, the laws, step and drive of the built-in engine.\n"
    << "units si\natom_style sphere\natom_modify map array\nboundary f f f\nnewton on\ncomm_modify vel yes\n"
    // Split along x only: the bed fills the bottom of a tall box.
    << "processors * 1 1\n"
    << "read_data " << kData
    << "\n"
    // The skin DemWorld picks, of the largest radius [m].
    << "neighbor " << kDefaultSkinFraction * g.radius_m * (1.0 + g.radius_spread) << " bin\n"
    << "neigh_modify delay 0 every 1 check yes exclude type 1 2 exclude type 2 2\n"
    << "pair_style granular\n"
    << "pair_coeff 1 1 " << LammpsGranularModel(g, g.friction) << "\n"
    << "pair_coeff * 2 " << LammpsGranularModel(g, c.plate_friction) << "\n"
    << "group bed type 1\ngroup plate type 2\n"
    << "fix g bed gravity " << gz << " vector 0 0 -1\n";
  const std::string wall = LammpsGranularModel(g, g.wall_friction);
  f << "fix wx bed wall/gran granular " << wall << " xplane 0 " << box.x() << " contacts\n"
    << "fix wy bed wall/gran granular " << wall << " yplane 0 " << box.y() << " contacts\n"
    << "fix wz bed wall/gran granular " << wall << " zplane 0 NULL contacts\n"
    << "fix int bed nve/sphere\n"
    << "timestep " << c.TimeStep() << "\n"
    << "variable t equal elapsed*dt\n"
    << "variable x0 equal " << pl.center.x() << "\nvariable z0 equal " << pl.center.z() << "\n"
    << "variable dx equal xcm(plate,x)-v_x0\nvariable dz equal xcm(plate,z)-v_z0\n"
    // The plate: a block whose faces are a granular-wall region that follows the proxy (LAMMPS has no force-driven
    // box). The proxy carries the plate's mass and is pushed along the axis only, so it moves along it only.
    << "region slab block " << lo.x() << " " << hi.x() << " " << lo.y() << " " << hi.y() << " " << lo.z() << " "
    << hi.z() << " side out move v_dx NULL v_dz units box\n"
    << "fix pw bed wall/gran/region granular " << LammpsGranularModel(g, c.plate_friction) << " region slab contacts\n"
    << "fix pint plate nve\n"
    // Grain-grain forces cancel in the sum: what the bed feels beyond gravity and the container is the plate.
    << "compute fb bed reduce sum fx fy fz\n"
    << "compute fw bed reduce sum f_wx[2] f_wy[2] f_wz[2] f_wx[3] f_wy[3] f_wz[3] f_wx[4] f_wy[4] f_wz[4]\n"
    << "variable mbed equal mass(bed)\n"
    << "variable Fx equal -(c_fb[1]-c_fw[1]-c_fw[2]-c_fw[3])\n"
    << "variable Fy equal -(c_fb[2]-c_fw[4]-c_fw[5]-c_fw[6])\n"
    << "variable Fz equal -(c_fb[3]+v_mbed*" << gz << "-c_fw[7]-c_fw[8]-c_fw[9])\n";
  char drive[256];
  std::snprintf(drive, sizeof(drive), "%.12g*sin(PI*v_t/%.12g)*(v_t<=%.12g)", d.profile.f_max_N(), d.profile.t_end_s(),
                d.profile.t_end_s());
  // Along the axis d = (cos, 0, -sin): the drive, the plate's weight and the bed's force.
  f << "variable drive equal " << drive << "\n"
    << "variable fa equal v_drive+" << c.plate_mass_kg * gz * sa << "+v_Fx*" << ca << "-v_Fz*" << sa << "\n"
    << "variable fax equal v_fa*" << ca << "\nvariable faz equal -v_fa*" << sa
    << "\n"
    // Defined after the walls, so that it sees this step's complete grain forces.
    << "fix drive plate addforce v_fax 0.0 v_faz\n";
  // The bed's force on each face, from the plate wall's per-grain contacts (force on the grain, contact point).
  f << "variable nx atom x-f_pw[5]\nvariable ny atom y-f_pw[6]\nvariable nz atom z-f_pw[7]\n"
    << "variable az atom f_pw[1]*(abs(v_nz)>=abs(v_nx))*(abs(v_nz)>=abs(v_ny))\n"
    << "variable ax atom (f_pw[1]-v_az)*(abs(v_nx)>=abs(v_ny))\n"
    << "variable ay atom f_pw[1]-v_az-v_ax\n";
  std::string faces = "compute faces bed reduce sum";
  for (int k = 0; k < kNumFaces; ++k) {
    for (int a = 0; a < 3; ++a) {
      f << "variable q" << k << a << " atom -" << kFaceMask[k] << "*f_pw[" << 2 + a << "]\n";
      faces += " v_q" + std::to_string(k) + std::to_string(a);
    }
  }
  f << faces << "\n";
  std::string line =
      "${t},${drive},$(xcm(plate,x):%.12g),$(xcm(plate,z):%.12g),$(vcm(plate,x):%.12g),"
      "$(vcm(plate,z):%.12g),$(v_Fx:%.12g),$(v_Fy:%.12g),$(v_Fz:%.12g)";
  std::string title = "t,drive,x,z,vx,vz,Fx,Fy,Fz";
  for (int k = 0; k < kNumFaces; ++k) {
    for (int a = 0; a < 3; ++a) {
      line += ",$(c_faces[" + std::to_string(3 * k + a + 1) + "]:%.12g)";
      title += ",f" + std::to_string(k) + "xyz"[a];
    }
  }
  f << "fix samples all print " << d.sample_every << " \"" << line << "\" file " << kSamples << " screen no title \""
    << title << "\"\n";
  // Dumps: the grains near the plate for the added-mass region, and the band across its width for the slices.
  f << "region near block " << lo.x() - reach << " " << hi.x() + reach << " " << lo.y() - reach << " " << hi.y() + reach
    << " " << lo.z() - reach << " " << hi.z() + reach << " move v_dx NULL v_dz units box\n"
    << "region band block INF INF " << lo.y() << " " << hi.y() << " INF INF units box\n"
    << "dump near all custom " << d.added_mass_every
    << " near.*.dump id type x y z vx vy vz radius mass\n"
    // Of those, only grains that may move with the plate (v . v_plate > threshold |v_plate|^2, which every grain
    // MeasureAddedMass counts satisfies), and the proxy: a few hundred grains per dump, not the bed.
    << "variable vdot atom vx*vcm(plate,x)+vy*vcm(plate,y)+vz*vcm(plate,z)\n"
    << "variable moving atom (v_vdot>" << c.added_mass_threshold
    << "*(vcm(plate,x)^2+vcm(plate,y)^2+vcm(plate,z)^2))+(type==2)\n"
    << "dump_modify near region near thresh v_moving > 0 format float %.12g\n";
  if (d.slice_every > 0) {
    f << "dump band all custom " << d.slice_every << " band.*.dump id type x y z vx vy vz radius mass\n"
      << "dump_modify band region band format float %.12g\n";
  }
  f << "thermo " << d.progress_every << "\nthermo_style custom step v_t\nthermo_modify flush yes\n"
    << "run " << d.steps << "\n";
  if (!f) throw std::runtime_error("cannot write '" + dir + "/" + kDeck + "'");
}

namespace {

struct Snapshot {
  std::int64_t step = 0;
  Particles grains;
  Vec3 plate_x = Vec3::Zero(), plate_v = Vec3::Zero();
  bool has_plate = false;
};

// A LAMMPS text dump of the columns the trial and preparation decks ask for (id type x y z vx vy vz radius mass).
Snapshot ReadDump(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot read LAMMPS dump '" + path + "'");
  Snapshot s;
  std::string line;
  auto expect = [&](const char* item) {
    if (!std::getline(f, line) || line.rfind(item, 0) != 0)
      throw std::runtime_error("LAMMPS dump '" + path + "': expected '" + item + "', read '" + line + "'");
  };
  expect("ITEM: TIMESTEP");
  f >> s.step;
  std::getline(f, line);
  expect("ITEM: NUMBER OF ATOMS");
  std::size_t n = 0;
  f >> n;
  std::getline(f, line);
  expect("ITEM: BOX BOUNDS");
  for (int i = 0; i < 3; ++i) std::getline(f, line);
  expect("ITEM: ATOMS id type x y z vx vy vz radius mass");
  s.grains.Reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    long id = 0;
    int type = 0;
    Vec3 x, v;
    double r = 0.0, m = 0.0;
    if (!(f >> id >> type >> x.x() >> x.y() >> x.z() >> v.x() >> v.y() >> v.z() >> r >> m))
      throw std::runtime_error("LAMMPS dump '" + path + "': atom " + std::to_string(i + 1) + " of " +
                               std::to_string(n) + " unreadable");
    if (type == 2) {
      s.plate_x = x, s.plate_v = v, s.has_plate = true;
      continue;
    }
    s.grains.x.push_back(x);
    s.grains.v.push_back(v);
    s.grains.w.push_back(Vec3::Zero());
    s.grains.radius.push_back(r);
    s.grains.mass.push_back(m);
    s.grains.inv_mass.push_back(1.0 / m);
    s.grains.inv_inertia.push_back(1.0 / (0.4 * m * r * r));
  }
  return s;
}

std::vector<std::vector<double>> ReadSamples(const std::string& path, std::size_t columns) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot read LAMMPS samples '" + path + "'");
  std::vector<std::vector<double>> rows;
  std::string line;
  std::getline(f, line);  // title
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<double> row;
    std::stringstream ss(line);
    for (std::string tok; std::getline(ss, tok, ',');) {
      try {
        row.push_back(std::stod(tok));
      } catch (const std::exception&) {
        throw std::runtime_error("LAMMPS samples '" + path + "': '" + tok + "' is not a number in '" + line + "'");
      }
    }
    if (row.size() != columns)
      throw std::runtime_error("LAMMPS samples '" + path + "': " + std::to_string(row.size()) + " columns, expected " +
                               std::to_string(columns));
    rows.push_back(std::move(row));
  }
  return rows;
}

std::vector<std::string> DumpFiles(const std::string& dir, const char* prefix, std::int64_t every, std::int64_t steps) {
  std::vector<std::string> out;
  if (every <= 0) return out;
  for (std::int64_t s = every; s <= steps; s += every) out.push_back(dir + "/" + prefix + std::to_string(s) + ".dump");
  return out;
}

Plate PlateAt(const Plate& rested, const Vec3& center, const Vec3& velocity) {
  Plate p = rested;
  p.center = center;
  p.velocity = velocity;
  return p;
}

}  // namespace

SweepTrial ReadLammpsTrial(const DemPlate& plate, const LammpsTrialDeck& d, const std::string& dir) {
  const DemPlateConfig& c = plate.config();
  const Plate& rested = plate.world().plate();
  const Vec3 axis = rested.axis, origin = plate.origin(), bottom_offset(0.0, 0.0, -rested.half_extents.z());
  SweepTrial t;
  t.angle_deg = d.angle_deg;
  t.profile = d.profile;
  core::HopMetricsTracker tracker(d.profile);
  const core::PlateState first = plate.State();
  tracker.Update(first);
  t.samples.push_back({first, plate.added_mass(), core::HopPhase::kLoading});
  constexpr std::size_t kColumns = 9 + 3 * kNumFaces;
  const std::vector<std::vector<double>> rows = ReadSamples(dir + "/" + kSamples, kColumns);
  if (rows.empty()) throw std::runtime_error("LAMMPS wrote no samples in '" + dir + "/" + kSamples + "'");
  AddedMassRegion unknown;  // between the added-mass dumps
  unknown.mass_kg = unknown.thickness_m = unknown.offset_m = unknown.mean_v_norm =
      std::numeric_limits<double>::quiet_NaN();
  for (const std::vector<double>& r : rows) {
    core::PlateState s;
    s.t_s = r[0];
    s.drive_force_N = r[1];
    const Vec3 center(r[2], rested.center.y(), r[3]);
    s.p_WPo_m = center + bottom_offset - origin;
    s.v_WPo_mps = Vec3(r[4], 0.0, r[5]);
    s.s_axis_m = s.p_WPo_m.dot(axis);
    s.v_axis_mps = s.v_WPo_mps.dot(axis);
    s.F_Po_W_N = Vec3(r[6], r[7], r[8]);
    for (int k = 0; k < kNumFaces; ++k) {
      const Vec3 F(r[9 + 3 * k], r[10 + 3 * k], r[11 + 3 * k]);
      const Vec3 n = PlateFaceNormal(k);
      s.faces[k].normal_W = F.dot(n) * n;
      s.faces[k].tangential_W = F - s.faces[k].normal_W;
    }
    s.n_bottom_N = std::max(0.0, s.faces[0].normal_W.z());
    s.f_friction_N = s.faces[0].tangential_W.norm();
    tracker.Update(s);
    t.samples.push_back({s, unknown, tracker.Current().phase});
  }
  // The added-mass region where LAMMPS dumped the grains near the plate, on the sample of that step.
  double peak = 0.0;
  std::size_t next = 1;
  for (const std::string& path : DumpFiles(dir, "near.", d.added_mass_every, d.steps)) {
    const Snapshot snap = ReadDump(path);
    if (!snap.has_plate) throw std::runtime_error("LAMMPS dump '" + path + "' has no plate proxy");
    const double t_dump = static_cast<double>(snap.step) * plate.TimeStep();
    while (next < t.samples.size() && t.samples[next].state.t_s < t_dump - 0.5 * plate.TimeStep()) {
      peak = std::max(peak, t.samples[next].state.v_WPo_mps.norm());
      ++next;
    }
    if (next >= t.samples.size()) break;
    peak = std::max(peak, t.samples[next].state.v_WPo_mps.norm());
    const Plate at = PlateAt(rested, snap.plate_x, snap.plate_v);
    t.samples[next].added_mass =
        MeasureAddedMass(snap.grains, at, c.added_mass_threshold, c.added_mass_reach_m, VNormFloor(peak));
    t.samples[next].state.added_mass_kg = t.samples[next].added_mass.mass_kg;
  }
  // The slices: the band across the plate's width at the drive's middle and end.
  for (const std::string& path : DumpFiles(dir, "band.", d.slice_every, d.steps)) {
    const Snapshot snap = ReadDump(path);
    if (!snap.has_plate) throw std::runtime_error("LAMMPS dump '" + path + "' has no plate proxy");
    FieldSlice sl;
    sl.t_s = static_cast<double>(snap.step) * plate.TimeStep();
    // The band is dumped every slice_every = round(t_end / 2 / dt) steps: the second dump lies within a step of t_end.
    if (sl.t_s > d.profile.t_end_s() + 1.01 * plate.TimeStep()) break;
    auto nearest =
        std::min_element(t.samples.begin(), t.samples.end(), [&](const TrialSample& a, const TrialSample& b) {
          return std::abs(a.state.t_s - sl.t_s) < std::abs(b.state.t_s - sl.t_s);
        });
    sl.plate = nearest->state;
    double peak_then = 0.0;
    for (const TrialSample& s : t.samples) {
      if (s.state.t_s <= sl.t_s + 1e-12) peak_then = std::max(peak_then, s.state.v_WPo_mps.norm());
    }
    for (std::size_t i = 0; i < snap.grains.size(); ++i) {
      const NormalizedVelocity n = NormalizeVelocity(snap.grains.v[i], snap.plate_v, VNormFloor(peak_then));
      const Vec3 x = snap.grains.x[i] - origin;
      sl.grains.push_back({x.x(), x.z(), snap.grains.radius[i], n.v_norm, n.horizontal, n.vertical});
    }
    t.slices.push_back(std::move(sl));
  }
  t.metrics = tracker.Current();
  t.bed = plate.bed_stats();
  t.geometry = TrialGeometryOf(plate);
  SummarizeSweepTrial(t);
  return t;
}

namespace {
const char* const kPrepData = "cloud.data";
const char* const kPrepDeck = "prepare.in";
const char* const kPrepDump = "bed.dump";
const char* const kPrepProgress = "GH_PREP";  // starts the deck's progress lines: phase, steps done, KE per grain
}  // namespace

void WriteLammpsPreparation(const BedSpec& spec, const std::string& dir) {
  const std::vector<PreparationPhase> schedule = PreparationSchedule(spec);
  const Particles cloud = RandomCloud(spec);
  const Vec3 box = spec.box_size_m;
  {
    double top = box.z();
    for (std::size_t i = 0; i < cloud.size(); ++i) top = std::max(top, cloud.x[i].z() + cloud.radius[i]);
    std::ofstream f = OpenOut(dir + "/" + kPrepData);
    // The top follows the grains once they move (boundary m).
    WriteDataHeaderAndGrains(f, "granular_hopper random cloud for LAMMPS (grains type 1)", cloud.size(), 1, box,
                             top + kDomainMarginM, cloud);
    if (!f) throw std::runtime_error("cannot write '" + dir + "/" + kPrepData + "'");
  }
  const GrainSpec& g = spec.grain;
  std::ofstream f = OpenOut(dir + "/" + kPrepDeck);
  f << "# Written by granular_hopper (dem_sweep --bed-engine lammps): the bed's preparation, every phase of the\n"
    << "# built-in engine's schedule with its laws, step and rest check.\n"
    << "units si\natom_style sphere\natom_modify map array\nboundary f f fm\nnewton on\ncomm_modify vel yes\n"
    // The bed ends as a flat slab at the bottom of the box: split across x and y only.
    << "processors * * 1\n"
    << "read_data " << kPrepData << "\n"
    << "neighbor " << kDefaultSkinFraction * g.radius_m * (1.0 + g.radius_spread) << " bin\n"
    << "neigh_modify delay 0 every 1 check yes\n"
    << "pair_style granular\n"
    << "fix g all gravity " << spec.gravity_mps2 << " vector 0 0 -1\n";
  if (spec.packing_drag_per_s > 0.0) {
    // DemWorld's drag: -drag m v on every grain, in every phase.
    for (const char* a : {"x", "y", "z"})
      f << "variable drag" << a << " atom -" << spec.packing_drag_per_s << "*mass*v" << a << "\n";
    f << "fix drag all addforce v_dragx v_dragy v_dragz\n";
  }
  f << "fix int all nve/sphere\n"
    << "compute tke all ke\ncompute rke all erotate/sphere\n"
    << "variable ke equal (c_tke+c_rke)/" << cloud.size()
    << "\n"
    // Thermo at each run's last step keeps the kinetic energy current for the checks between runs.
    << "thermo_style custom step c_tke c_rke\nthermo 0\n";
  for (std::size_t k = 0; k < schedule.size(); ++k) {
    const PreparationPhase& ph = schedule[k];
    const std::string wall = LammpsGranularModel(ph.laws, ph.laws.wall_friction);
    const std::int64_t chunks = (ph.steps + ph.chunk_steps - 1) / ph.chunk_steps;
    f << "\n# " << ph.name << ": at most " << ph.steps << " steps of " << ph.dt_s << " s\n"
      << "pair_coeff 1 1 " << LammpsGranularModel(ph.laws, ph.laws.friction) << "\n";
    // LAMMPS cannot change a wall's coefficients: the walls are made again with the phase's laws, which drops the
    // grains' tangential and rolling springs on the walls (the built-in engine keeps them).
    if (k > 0) f << "unfix wx\nunfix wy\nunfix wz\n";
    f << "fix wx all wall/gran granular " << wall << " xplane 0 " << box.x() << "\n"
      << "fix wy all wall/gran granular " << wall << " yplane 0 " << box.y() << "\n"
      << "fix wz all wall/gran granular " << wall << " zplane 0 NULL\n"
      << "timestep " << ph.dt_s << "\nrun 0 post no\n"
      << "variable c" << k << " loop " << chunks << "\nlabel chunk" << k
      << "\n"
      // Chunks of chunk_steps, the last one short (this LAMMPS has no two-argument min).
      << "variable done equal v_c" << k << "*" << ph.chunk_steps << "-(v_c" << k << "==" << chunks << ")*"
      << chunks * ph.chunk_steps - ph.steps << "\n"
      << "run $(v_done-(v_c" << k << "-1)*" << ph.chunk_steps << ") pre no post no\n"
      << "print \"" << kPrepProgress << " " << k << " $(v_done) $(v_ke:%.10g)\"\n";
    if (ph.rest_ke_per_grain_J > 0.0) {
      f << "if \"$(v_done) >= " << ph.min_steps << " && $(v_ke:%.10g) < " << ph.rest_ke_per_grain_J
        << "\" then \"jump SELF rested" << k << "\"\n";
    }
    f << "next c" << k << "\njump SELF chunk" << k << "\nlabel rested" << k << "\nvariable c" << k << " delete\n";
  }
  f << "\nwrite_dump all custom " << kPrepDump
    << " id type x y z vx vy vz radius mass modify sort id format float %.17g\n";
  if (!f) throw std::runtime_error("cannot write '" + dir + "/" + kPrepDeck + "'");
}

Particles ReadLammpsBed(const std::string& dir, std::size_t count) {
  Snapshot s = ReadDump(dir + "/" + kPrepDump);
  if (s.grains.size() != count) {
    throw std::runtime_error("LAMMPS bed '" + dir + "/" + kPrepDump + "' holds " + std::to_string(s.grains.size()) +
                             " grains, expected " + std::to_string(count));
  }
  std::fill(s.grains.v.begin(), s.grains.v.end(), Vec3::Zero());
  std::fill(s.grains.w.begin(), s.grains.w.end(), Vec3::Zero());
  return std::move(s.grains);
}

Particles PrepareBedInLammps(const BedSpec& spec, const LammpsOptions& o, const BedProgress& progress) {
  const BedEstimate estimate = RequireBedFits(spec);
  if (o.work_dir.empty()) throw core::InvalidArgument("the LAMMPS engine needs a work directory");
  RequireLammps(o);
  if (progress) progress("estimate: " + estimate.Describe(spec.count) + " (in LAMMPS)", 0.0, 0.0);
  const std::vector<PreparationPhase> schedule = PreparationSchedule(spec);
  const std::string dir = o.work_dir + "/bed";
  ::mkdir(o.work_dir.c_str(), 0755);
  ::mkdir(dir.c_str(), 0755);
  WriteLammpsPreparation(spec, dir);
  std::remove((dir + "/" + kPrepDump).c_str());  // an earlier run's bed must not pass for this one's
  const std::size_t tag = std::strlen(kPrepProgress);
  RunLammps(o, dir, kPrepDeck, "the bed's preparation", [&](const char* l) {
    int k = 0;
    long long done = 0;
    double ke = 0.0;
    if (!progress || std::strncmp(l, kPrepProgress, tag) != 0) return;
    if (std::sscanf(l + tag, "%d %lld %lf", &k, &done, &ke) != 3 || k < 0 || k >= static_cast<int>(schedule.size()))
      return;
    const PreparationPhase& ph = schedule[static_cast<std::size_t>(k)];
    progress(ph.name, static_cast<double>(done) / static_cast<double>(ph.steps), ke);
  });
  return ReadLammpsBed(dir, static_cast<std::size_t>(spec.count));
}

BedEngine LammpsBedEngine(const LammpsOptions& o) {
  BedEngine e;
  e.name = "lammps " + std::to_string(o.ranks) + " ranks";
  e.prepare = [o](const BedSpec& spec, const BedProgress& progress) { return PrepareBedInLammps(spec, o, progress); };
  return e;
}

std::vector<SweepTrial> RunLammpsSweep(const DemPlateConfig& base, const SweepOptions& o, const LammpsOptions& lammps,
                                       const SweepProgress& progress, const DemProgress& bed_progress) {
  if (o.angles_deg.empty()) throw core::InvalidArgument("dem sweep: no angles");
  for (double angle : o.angles_deg) core::RequireIn("sweep angle", angle, core::Interval::OpenClosed(0.0, 90.0), "deg");
  if (lammps.work_dir.empty()) throw core::InvalidArgument("the LAMMPS engine needs a work directory");
  core::RequireIn("samples between added-mass dumps", lammps.added_mass_every_samples, core::Interval::Closed(1, 1e6),
                  "");
  RequireLammps(lammps);  // before the (long) preparation
  ::mkdir(lammps.work_dir.c_str(), 0755);
  DemPlate plate(base, bed_progress);
  const double room = 0.5 * (base.bed.box_size_m.x() - base.plate_size_m.x());
  std::vector<SweepTrial> out;
  for (double angle : o.angles_deg) {
    const auto wall0 = std::chrono::steady_clock::now();
    const double back = o.start_back_fraction * room * std::cos(core::DegToRad(angle));
    plate.SetPlateStartBack(back);
    LammpsTrialDeck d;
    d.angle_deg = angle;
    d.profile = core::KickoffProfile::HalfSine(o.f_max_N, o.t_end_s, core::DegToRad(angle));
    const double dt = plate.TimeStep();
    d.steps = core::TrialSteps(d.profile, o.post_drive_s, dt, o.max_steps);
    plate.Reset(core::DegToRad(angle));
    d.sample_every = std::max<std::int64_t>(1, std::llround(1.0 / (o.sample_rate_hz * dt)));
    d.added_mass_every = d.sample_every * lammps.added_mass_every_samples;
    d.slice_every = std::max<std::int64_t>(1, std::llround(0.5 * o.t_end_s / dt));
    d.progress_every = static_cast<int>(std::max<std::int64_t>(1, d.steps / 200));
    char name[32];
    std::snprintf(name, sizeof(name), "/angle_%g", angle);
    const std::string dir = lammps.work_dir + name;
    ::mkdir(dir.c_str(), 0755);
    WriteLammpsTrial(plate.config(), plate.world(), d, dir);
    bool in_thermo = false;
    RunLammps(lammps, dir, kDeck, "the intrusion at " + core::FormatShort(angle) + " deg", [&](const char* l) {
      if (std::strstr(l, "Step") && std::strstr(l, "v_t")) in_thermo = true;
      long long step = 0;
      if (in_thermo && progress && std::sscanf(l, "%lld", &step) == 1) {
        progress(angle, static_cast<double>(step) / static_cast<double>(d.steps),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
      }
    });
    SweepTrial t = ReadLammpsTrial(plate, d, dir);
    t.start_back_m = back;
    t.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    out.push_back(std::move(t));
  }
  return out;
}

}  // namespace granular_hopper::dem
