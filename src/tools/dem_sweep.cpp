// dem_sweep: the paper's DEM study in one command. Runs the kick at 90/60/30 deg (or --angles) on one
// prepared bed and writes the figures' data, the sweep table, the ROM friction table and a recording bag per
// trial, then draws the figures (scripts/plot_dem_sweep.py). With --engine lammps each intrusion runs in LAMMPS over
// MPI (dem::RunLammpsSweep) and is read back into the same outputs; with --bed-engine lammps the bed's preparation
// runs there too (dem::PrepareBedInLammps).
//   rosrun granular_hopper dem_sweep --config CONFIG.yaml --out DIR [--angles 90,60,30] [--fmax 500]
//                                    [--tend 0.1] [--threads N] [--no-plots]
//                                    [--engine builtin|lammps] [--bed-engine builtin|lammps] [--ranks N]
//                                    [--mpirun CMD] [--lmp PATH] [--resume] [--checkpoint-every S]
#include <sys/stat.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>

#include <ros/package.h>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/core/process.h"
#include "granular_hopper/core/stop.h"
#include "granular_hopper/core/yaml_reader.h"
#include "granular_hopper/dem/lammps_engine.h"
#include "granular_hopper/dem/sweep.h"
#include "granular_hopper/plate_scenario.h"
#include "granular_hopper/ros/trial_bag.h"
#include "tool_args.h"

namespace {

int Usage(const char* why) {
  if (why) std::fprintf(stderr, "dem_sweep: %s\n", why);
  std::fprintf(
      stderr,
      "usage: dem_sweep --config CONFIG.yaml --out DIR [--angles 90,60,30] [--fmax 500] [--tend 0.1]\n"
      "                 [--threads N] [--no-plots] [--engine builtin|lammps] [--bed-engine builtin|lammps]\n"
      "                 [--ranks N] [--mpirun CMD] [--lmp PATH] [--resume] [--checkpoint-every S]\n"
      "  --engine lammps  each angle's intrusion in LAMMPS over MPI (the plate rested here); its decks, logs and\n"
      "                   dumps go to OUT/lammps\n"
      "  --bed-engine lammps  the bed's preparation in LAMMPS over MPI too (OUT/lammps/bed; cached under its own\n"
      "                   key, no checkpoints); either engine's intrusions run on it\n"
      "  --ranks N        MPI ranks for LAMMPS (default 1)\n"
      "  --mpirun CMD     launcher before the LAMMPS binary, {ranks} replaced (default\n"
      "                   'mpirun --allow-run-as-root --oversubscribe -np {ranks}'; 'srun -n {ranks}' on Slurm)\n"
      "  --lmp PATH       the LAMMPS binary (default lmp, Debian's lammps package)\n"
      "  --checkpoint-every S  the bed's preparation saves its state to OUT/bed.ckpt, the sweep to\n"
      "                   OUT/sweep.ckpt, at most every S s of wall time (default 600; 0: as often as they can)\n"
      "  --resume         continue from OUT/bed.ckpt or OUT/sweep.ckpt (bit-identical to a run never stopped)\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace granular_hopper;
  // Ctrl-C stops the bed's preparation or the sweep within a second; nothing half-made is cached or written.
  std::signal(SIGINT, [](int) { core::RequestStop(); });
  std::signal(SIGTERM, [](int) { core::RequestStop(); });
  std::string config_path, out_dir;
  dem::SweepOptions options;
  int threads = 0;
  bool plots = true;
  std::string engine = "builtin", bed_engine = "builtin";
  dem::LammpsOptions lammps;
  bool resume = false;
  double checkpoint_every_s = 600.0;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (tools::IsRosRemapArg(a)) continue;
      auto value = [&] { return tools::NextArg(argc, argv, i); };
      if (a == "--config")
        config_path = value();
      else if (a == "--out")
        out_dir = value();
      else if (a == "--fmax")
        options.f_max_N = tools::ParseNumber(a, value());
      else if (a == "--tend")
        options.t_end_s = tools::ParseNumber(a, value());
      else if (a == "--threads")
        threads = static_cast<int>(tools::ParseNumber(a, value()));
      else if (a == "--no-plots")
        plots = false;
      else if (a == "--engine")
        engine = value();
      else if (a == "--bed-engine")
        bed_engine = value();
      else if (a == "--ranks")
        lammps.ranks = static_cast<int>(tools::ParseNumber(a, value()));
      else if (a == "--mpirun")
        lammps.mpirun = value();
      else if (a == "--lmp")
        lammps.lmp = value();
      else if (a == "--resume")
        resume = true;
      else if (a == "--checkpoint-every")
        checkpoint_every_s = tools::ParseNumber(a, value());
      else if (a == "--angles") {
        options.angles_deg.clear();
        std::stringstream ss(value());
        for (std::string tok; std::getline(ss, tok, ',');) options.angles_deg.push_back(tools::ParseNumber(a, tok));
      } else if (a == "-h" || a == "--help") {
        Usage(nullptr);
        return 0;
      } else {
        return Usage(("unknown argument '" + a + "'").c_str());
      }
    }
    if (config_path.empty() || out_dir.empty()) return Usage("--config and --out are required");
    if (engine != "builtin" && engine != "lammps")
      return Usage(("--engine '" + engine + "': expected builtin or lammps").c_str());
    if (bed_engine != "builtin" && bed_engine != "lammps")
      return Usage(("--bed-engine '" + bed_engine + "': expected builtin or lammps").c_str());
    if (lammps.ranks < 1) return Usage(("--ranks " + std::to_string(lammps.ranks) + ": expected at least 1").c_str());
    PlateScenario sc = LoadPlateScenarioFile(config_path);
    if (sc.backend != "dem")
      throw core::ConfigError("'" + config_path + "' is a " + sc.backend + " scenario; dem_sweep needs backend: dem");
    if (threads > 0) sc.dem.threads = threads;
    options.post_drive_s = sc.simulation.post_drive_s;
    options.max_steps = sc.simulation.max_steps;
    ::mkdir(out_dir.c_str(), 0755);
    struct stat st;
    if (::stat(out_dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
      throw std::runtime_error("cannot create '" + out_dir + "'");

    dem::DemPlateConfig config = MakeDemPlateConfig(sc);
    // A preparation in LAMMPS has no checkpoint of its own.
    if (bed_engine == "builtin") config.checkpoint = {out_dir + "/bed.ckpt", checkpoint_every_s, resume};
    options.checkpoint = {out_dir + "/sweep.ckpt", checkpoint_every_s, resume};
    const bool bed_ckpt = ::stat(config.checkpoint.path.c_str(), &st) == 0;
    const bool sweep_ckpt = ::stat(options.checkpoint.path.c_str(), &st) == 0;
    if (resume && sweep_ckpt)
      std::printf("dem_sweep: --resume: the sweep continues from %s\n", options.checkpoint.path.c_str());
    else if (resume && !bed_ckpt)
      std::printf(
          "dem_sweep: --resume: no checkpoint at %s%s%s, the bed is prepared from the start (or read from the "
          "cache)\n",
          config.checkpoint.path.c_str(), config.checkpoint.path.empty() ? "" : " or ",
          options.checkpoint.path.c_str());
    if (!resume && (bed_ckpt || sweep_ckpt))
      std::printf("dem_sweep: %s holds a stopped %s; it is started afresh (--resume continues it)\n",
                  (sweep_ckpt ? options.checkpoint.path : config.checkpoint.path).c_str(),
                  sweep_ckpt ? "sweep" : "preparation");
    const bool on_lammps = engine == "lammps";
    lammps.work_dir = out_dir + "/lammps";
    if (bed_engine == "lammps") config.bed_engine = dem::LammpsBedEngine(lammps);
    const std::string ranks = std::to_string(lammps.ranks) + " MPI rank(s)";
    const std::string where = (on_lammps ? "LAMMPS on " + ranks : std::to_string(config.threads) + " thread(s)") +
                              (bed_engine == "lammps" ? ", the bed prepared in LAMMPS on " + ranks : "");
    std::printf("dem_sweep: %s, %lld grains, dt %s s, %s, angles", config_path.c_str(),
                static_cast<long long>(config.bed.count), core::FormatShort(config.TimeStep()).c_str(), where.c_str());
    for (double a : options.angles_deg) std::printf(" %g", a);
    std::printf(" deg\n");
    std::fflush(stdout);
    double last = -10.0, last_angle = -1.0;
    // The rate counts from the trial's start, the plate's rest on the bed included.
    const double grains = static_cast<double>(config.bed.count);
    const dem::SweepProgress trial_progress = [&](double angle, double fraction, double wall_s) {
      if (angle != last_angle) last = -10.0, last_angle = angle;  // a new trial's clock starts at 0
      if (wall_s - last < 5.0 && fraction < 1.0) return;
      last = wall_s;
      const double steps =
          core::TrialSteps(core::KickoffProfile::HalfSine(options.f_max_N, options.t_end_s, core::DegToRad(angle)),
                           options.post_drive_s, config.TimeStep(), options.max_steps);
      std::printf("  %4g deg: %3.0f%%  %.0f s, %.3g particle-steps/s, ETA %.0f s\n", angle, 100.0 * fraction, wall_s,
                  fraction * steps * grains / std::max(wall_s, 1e-9),
                  wall_s * (1.0 - fraction) / std::max(fraction, 1e-9));
      std::fflush(stdout);
    };
    const dem::DemProgress prepare_progress = [](const std::string& phase, double fraction, double ke) {
      // One line per phase start and then every 10 s of wall time; a phase's ETA is to its time limit (it ends
      // sooner once the grains are at rest).
      static std::string shown_phase, phase_now;
      static auto shown_at = std::chrono::steady_clock::now(), phase_start = shown_at;
      const auto now = std::chrono::steady_clock::now();
      if (phase != phase_now) phase_now = phase, phase_start = now;
      if (phase == shown_phase && std::chrono::duration<double>(now - shown_at).count() < 10.0) return;
      shown_phase = phase;
      shown_at = now;
      const double in_phase = std::chrono::duration<double>(now - phase_start).count();
      std::printf("  preparing the bed: %s %.0f%% (kinetic energy %.3g J per grain", phase.c_str(), 100.0 * fraction,
                  ke);
      if (fraction > 0.0 && in_phase > 1.0)
        std::printf(", %.0f s in this phase, ETA at most %.0f s", in_phase, in_phase * (1.0 - fraction) / fraction);
      std::printf(")\n");
      std::fflush(stdout);
    };
    const auto sweep = on_lammps ? dem::RunLammpsSweep(config, options, lammps, trial_progress, prepare_progress)
                                 : dem::RunSweep(config, options, trial_progress, prepare_progress);
    const dem::BedStats& bed = sweep.front().bed;
    std::printf("  bed: porosity %.4f in the core (%lld grains), surface %.1f mm above the floor\n", bed.porosity,
                static_cast<long long>(bed.core_grains), 1e3 * bed.surface_z_m);
    dem::WriteSweep(sweep, out_dir,
                    "'" + config_path + "'" + (on_lammps || bed_engine == "lammps" ? " (" + where + ")" : ""));
    const std::string yaml = core::EmitYaml(ToYaml(sc));
    for (const auto& t : sweep) {
      std::vector<core::PlateState> states;
      for (const auto& s : t.samples) states.push_back(s.state);
      char name[64];
      std::snprintf(name, sizeof(name), "/trial_%g.bag", t.angle_deg);
      granular_hopper_ros::WriteTrialBag(out_dir + name, states, t.profile, yaml, 1.0);
    }
    // The summary table: sweep.csv's columns, then the wall time.
    std::printf("\n");
    for (const dem::SweepColumn& c : dem::SweepColumns()) std::printf("  %s", c.label);
    std::printf("  wall[s]\n");
    for (const auto& t : sweep) {
      for (const dem::SweepColumn& c : dem::SweepColumns()) {
        const int width = static_cast<int>(std::strlen(c.label));
        const double v = c.scale * (t.*c.field);
        if (c.precision < 0)
          std::printf("  %*g", width, v);
        else
          std::printf("  %*.*f", width, c.precision, v);
      }
      std::printf("  %7.0f\n", t.wall_time_s);
    }
    std::printf(
        "  (paper, for comparison: steady mu_eff ~0.15 at 60 deg, ~0.37 at 30 deg; depth and speed grow as the "
        "angle falls. mu_eff: bottom face's friction / its normal force; mu_total: the whole bed force's in-plane / "
        "normal part; floor, end wall: the plate's closest approach)\n");
    for (const std::string& w : dem::BoxWarnings(sweep, config.added_mass_reach_m))
      std::printf("  warning: %s\n", w.c_str());
    std::printf("wrote %s/sweep.csv, friction_table.yaml, trial_*.csv, field_*.csv, trial_*.bag\n", out_dir.c_str());
    if (plots) {
      const std::string script = ros::package::getPath("granular_hopper") + "/scripts/plot_dem_sweep.py";
      if (core::RunProgram({"/usr/bin/python3", script, out_dir}) != 0)
        std::fprintf(stderr, "dem_sweep: plotting failed (/usr/bin/python3 %s %s)\n", script.c_str(), out_dir.c_str());
    }
    return 0;
  } catch (const core::Interrupted& e) {
    // A preparation in LAMMPS, or one stopped before its first checkpoint, leaves nothing to resume.
    std::string saved;
    for (const char* name : {"/sweep.ckpt", "/bed.ckpt"}) {
      struct stat st;
      if (saved.empty() && ::stat((out_dir + name).c_str(), &st) == 0) saved = out_dir + name;
    }
    std::fprintf(stderr, "dem_sweep: %s (no bed cached, no results written; %s)\n", e.what(),
                 saved.empty() ? "no checkpoint was written: a rerun starts afresh"
                               : ("--resume continues from " + saved).c_str());
    return 130;  // as a shell reports a process ended by SIGINT
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dem_sweep: %s\n", e.what());
    return 1;
  }
}
