// robot_table3: the paper's Table III on our robot model, and a search over kick-off angle and spring shape.
//   rosrun granular_hopper robot_table3 --out DIR [--config config/robot_rom.yaml] [--angle 60]
//                                       [--friction-table FILE] [--dem config/robot_dem.yaml]
//                                       [--dem-repeats N] [--dem-sweep SWEEP.csv] [--no-plots] [--no-search]
// Prints the paper's figures beside ours (fixed mu 0.5 against mu(theta) from the friction table, which
// --friction-table replaces, e.g. with a dem_sweep's friction_table.yaml), writes table3.csv, stance.csv (the foot's
// pitch and the sinkage of its rear and front ends through each stance), search.csv (angle x spring stiffness x
// friction) and, unless --no-plots, tradeoff.png. --dem adds the row of the same robot with its foot on the DEM bed
// (minutes: the bed's grains step with the robot; with --dem-repeats N the mean of N hops stood 5 mm apart on the
// bed, with their spread) and says which reduced-order model comes closer to it.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/core/process.h"
#include "granular_hopper/core/yaml_reader.h"
#include "granular_hopper/robot_scenario.h"
#include "granular_hopper/ros/launch_end.h"
#include "tool_args.h"

namespace {

using namespace granular_hopper;

int Usage(const char* why) {
  if (why) std::fprintf(stderr, "robot_table3: %s\n", why);
  std::fprintf(stderr,
               "usage: robot_table3 --out DIR [--config robot_rom.yaml] [--angle DEG] [--friction-table FILE]"
               " [--dem robot_dem.yaml] [--dem-repeats N] [--dem-sweep SWEEP.csv] [--no-plots] [--no-search]\n");
  return 2;
}

struct Row {
  std::string friction;
  double angle_deg, stiffness;
  robot::HopResult r;
};

// One step of a stance: the foot's pitch and how deep its rear and front ends are (the paper's Fig. 11).
struct StanceSample {
  double t_s, pitch_rad, rear_depth_m, front_depth_m, n_N, f_N;
};

struct TracedHop {
  robot::HopResult r;
  std::vector<StanceSample> stance;
  double pitch_min_rad = 0.0, pitch_max_rad = 0.0, pitch_takeoff_rad = 0.0;
  double wall_s = 0.0;         // the whole hop
  double stance_wall_s = 0.0;  // release to take-off
};

TracedHop RunTraced(robot::HopperDynamics& robot, const RobotScenario& sc, double angle_deg) {
  const auto t0 = std::chrono::steady_clock::now();
  robot::Hop hop(robot, core::DegToRad(angle_deg), robot::LegDrive::kSpring, std::nullopt, sc.hop);
  TracedHop out;
  out.pitch_min_rad = std::numeric_limits<double>::infinity();
  out.pitch_max_rad = -out.pitch_min_rad;
  const double half = 0.5 * robot.params().model.sole_length_m;
  while (!hop.Done()) {
    const bool stance = hop.phase() == robot::RobotPhase::kStance;
    hop.Step();
    if (!stance) continue;
    robot::FootMotion f = robot.Foot();
    f.angle_rad = std::remainder(f.angle_rad, 2.0 * M_PI);  // the linkage's angles carry whole turns
    const robot::Vec2 tip = robot::Rotate(f.angle_rad, robot::Vec2(half, 0.0));
    out.stance.push_back({robot.state().t_s, f.angle_rad, -(f.p_WSo - tip).y(), -(f.p_WSo + tip).y(),
                          robot.contact().n_N, robot.contact().f_friction_N});
    out.pitch_min_rad = std::min(out.pitch_min_rad, f.angle_rad);
    out.pitch_max_rad = std::max(out.pitch_max_rad, f.angle_rad);
    out.pitch_takeoff_rad = f.angle_rad;
    out.stance_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  out.r = hop.result();
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

constexpr double kDemRepeatShift_m = 0.005;

// The mean of several hops' figures (the first hop's stance trace), for the DEM row.
TracedHop MeanOf(const std::vector<TracedHop>& hops) {
  TracedHop m = hops.front();
  const double n = static_cast<double>(hops.size());
  auto mean = [&](auto field) {
    double sum = 0.0;
    for (const TracedHop& h : hops) sum += field(h);
    return sum / n;
  };
  m.r.efficiency = mean([](const TracedHop& h) { return h.r.efficiency; });
  m.r.slip_m = mean([](const TracedHop& h) { return std::abs(h.r.slip_m); });
  m.r.sinkage_m = mean([](const TracedHop& h) { return h.r.sinkage_m; });
  m.r.peak_foot_force_N = mean([](const TracedHop& h) { return h.r.peak_foot_force_N; });
  m.pitch_min_rad = mean([](const TracedHop& h) { return h.pitch_min_rad; });
  m.pitch_max_rad = mean([](const TracedHop& h) { return h.pitch_max_rad; });
  m.pitch_takeoff_rad = mean([](const TracedHop& h) { return h.pitch_takeoff_rad; });
  return m;
}

double SpreadOf(const std::vector<TracedHop>& hops, double (*field)(const TracedHop&)) {
  if (hops.size() < 2) return 0.0;
  double sum = 0.0, sum2 = 0.0;
  for (const TracedHop& h : hops) {
    sum += field(h);
    sum2 += field(h) * field(h);
  }
  const double n = static_cast<double>(hops.size());
  return std::sqrt(std::max(0.0, (sum2 - sum * sum / n) / (n - 1.0)));
}

// A mu(theta) table file as dem_sweep writes it (angle_deg: [...], mu: [...]) into the terrain's friction table.
void ReadFrictionTable(const std::string& path, RobotScenario& sc) {
  const YAML::Node t = core::LoadYamlFile(path);
  core::YamlReader r(t, "");
  sc.terrain.friction.table_angle_deg = r.NumberList("angle_deg", core::Interval::Closed(0.0, 90.0), "deg");
  sc.terrain.friction.table_mu = r.NumberList("mu", core::Interval::Closed(0.0, 10.0), "");
  r.RejectUnknownKeys();
  RobotScenario check = sc;
  check.terrain.friction.mode = "table";
  core::UnderKey("'" + path + "'", [&] { MakeRomTerrainLaws(check.terrain); });
}

}  // namespace

int Run(int argc, char** argv) {
  std::string out_dir, config, dem_sweep, dem_config, friction_table;
  double angle_deg = std::numeric_limits<double>::quiet_NaN();
  bool plots = true, search = true;
  int dem_repeats = 1;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (tools::IsRosRemapArg(a)) continue;
      auto value = [&] { return tools::NextArg(argc, argv, i); };
      if (a == "--out")
        out_dir = value();
      else if (a == "--config")
        config = value();
      else if (a == "--angle")
        angle_deg = tools::ParseNumber(a, value());
      else if (a == "--dem-sweep")
        dem_sweep = value();
      else if (a == "--no-plots")
        plots = false;
      else if (a == "--no-search")
        search = false;
      else if (a == "--dem")
        dem_config = value();
      else if (a == "--friction-table")
        friction_table = value();
      else if (a == "--dem-repeats")
        dem_repeats = static_cast<int>(tools::ParseNumber(a, value()));
      else if (a == "-h" || a == "--help") {
        Usage(nullptr);
        return 0;
      } else
        return Usage(("unknown argument '" + a + "'").c_str());
    }
    if (out_dir.empty()) return Usage("--out is required");
    core::RequireIn("--dem-repeats", dem_repeats, core::Interval::Closed(1, 20));
    const std::string root = tools::PackageRoot("config/robot_rom.yaml");
    if (config.empty()) config = root + "/config/robot_rom.yaml";
    RobotScenario sc = LoadRobotScenarioFile(config);
    if (!friction_table.empty()) ReadFrictionTable(friction_table, sc);
    if (!std::isnan(angle_deg)) {
      core::RequireIn("--angle", angle_deg, core::Interval::OpenClosed(0.0, 90.0), "deg");
      sc.kick_angle_rad = core::DegToRad(angle_deg);
    }
    angle_deg = core::RadToDeg(sc.kick_angle_rad);
    std::error_code made;
    std::filesystem::create_directories(out_dir, made);
    if (made) throw core::InvalidArgument("cannot create '" + out_dir + "': " + made.message());

    // Table III.
    RobotScenario fixed = sc, variable = sc;
    fixed.terrain.friction.mode = "fixed";
    variable.terrain.friction.mode = "table";
    robot::HopperDynamics robot_fixed(MakeHopperParams(fixed)), robot_variable(MakeHopperParams(variable));
    const TracedHop tf = RunTraced(robot_fixed, fixed, angle_deg), tv = RunTraced(robot_variable, variable, angle_deg);
    const robot::HopResult &rf = tf.r, &rv = tv.r;
    std::optional<TracedHop> td;
    std::string dem_desc;
    double dem_mu = 0.0;
    std::vector<TracedHop> dem_hops;
    if (!dem_config.empty()) {
      RobotScenario d = LoadRobotScenarioFile(dem_config);
      if (d.backend != "dem") throw core::InvalidArgument("--dem " + dem_config + ": its backend is not dem");
      dem_mu = d.dem.plate_friction;
      const double back0 = d.dem.plate_start_back_m;
      for (int k = 0; k < dem_repeats; ++k) {
        // A bed is one sample of its grains: each repeat stands the robot 5 mm further along the same bed.
        d.dem.plate_start_back_m = back0 + kDemRepeatShift_m * (k - 0.5 * (dem_repeats - 1));
        std::fprintf(stderr,
                     "[robot_table3] DEM hop %d of %d (foot %+.1f mm from the configured spot): the bed, the "
                     "robot settling on it, its hop (minutes)\n",
                     k + 1, dem_repeats, 1e3 * (back0 - d.dem.plate_start_back_m));
        double last = 0.0;
        const auto t0 = std::chrono::steady_clock::now();
        std::unique_ptr<robot::HopperDynamics> robot =
            MakeHopper(d, [&](const std::string& phase, double fraction, double) {
              const double now = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
              if (now - last < 10.0) return;
              last = now;
              std::fprintf(stderr, "[robot_table3] preparing the bed: %s %.0f%%\n", phase.c_str(), 100.0 * fraction);
            });
        robot->SetSettleProgress([&](double settled, double max_s) {
          const double now = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          if (now - last < 10.0) return;
          last = now;
          std::fprintf(stderr, "[robot_table3] the robot settles on the bed: %.3f of at most %.3f s\n", settled, max_s);
        });
        dem_desc = robot->bed()->Describe();
        const auto t1 = std::chrono::steady_clock::now();
        robot->Stand(core::DegToRad(angle_deg) - M_PI / 2);
        const double standing = robot->contact().n_N / (robot->TotalMass() * d.gravity_mps2);
        const double stand_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
        TracedHop t = RunTraced(*robot, d, angle_deg);
        const double steps = t.r.takeoff_time_s / robot->dt_s();
        if (k == 0) std::printf("%s\n", dem_desc.c_str());
        std::printf(
            "  DEM hop %d: settled in %.3f s of sim time (%.1f s wall), foot force %.4f of its weight; stance %.4f s "
            "= %.0f coupled steps in %.1f s wall (%.3g particle-steps/s; the whole hop %.1f s wall); efficiency %.3f, "
            "slip %.1f mm, sinkage %.1f mm\n",
            k + 1, robot->settle_time_s(), stand_s, standing, t.r.takeoff_time_s, steps, t.stance_wall_s,
            steps * static_cast<double>(robot->bed()->Grains().size()) / std::max(t.stance_wall_s, 1e-9), t.wall_s,
            t.r.efficiency, std::abs(t.r.slip_m) * 1e3, t.r.sinkage_m * 1e3);
        dem_hops.push_back(std::move(t));
      }
      td = MeanOf(dem_hops);
    }
    std::string table_desc;
    for (std::size_t i = 0; i < sc.terrain.friction.table_angle_deg.size(); ++i) {
      table_desc += (i ? ", " : "") + core::FormatShort(sc.terrain.friction.table_mu[i], 3) + " at " +
                    core::FormatShort(sc.terrain.friction.table_angle_deg[i], 3) + " deg";
    }
    std::printf(
        "Table III: hopping efficiency = kinetic energy after take-off / energy used (kick at %.0f deg, "
        "%.2f kg robot, %.0f J spring)\n",
        angle_deg, MakeHopperParams(sc).model.TotalMass(), sc.spring.stored_energy_J);
    std::printf("  %-26s %10s %10s %10s %10s %9s %18s   %s\n", "condition", "paper", "ours", "slip [mm]", "sink [mm]",
                "peak [N]", "foot pitch [deg]", "friction");
    std::printf("  %-26s %10s %10s %10s %10s %9s %18s   %s\n", "experiment", "0.35+-0.01", "-", "-", "-", "-", "-",
                "(paper's robot)");
    auto row = [&](const char* name, const char* paper, const TracedHop& t, const std::string& friction) {
      char pitch[64];
      std::snprintf(pitch, sizeof(pitch), "%.1f..%.1f (%.1f)", core::RadToDeg(t.pitch_min_rad),
                    core::RadToDeg(t.pitch_max_rad), core::RadToDeg(t.pitch_takeoff_rad));
      std::printf("  %-26s %10s %10.3f %10.1f %10.1f %9.0f %18s   %s\n", name, paper, t.r.efficiency,
                  std::abs(t.r.slip_m) * 1e3, t.r.sinkage_m * 1e3, t.r.peak_foot_force_N, pitch, friction.c_str());
    };
    row("sim. (fixed coefficient)", "0.46", tf, "mu = " + core::FormatShort(sc.terrain.friction.mu, 3));
    row("sim. (variable coefficient)", "0.31", tv, "mu(theta): " + table_desc);
    if (td) row("sim. (DEM bed)", "-", *td, "grains, grain-foot mu " + core::FormatShort(dem_mu, 3));
    if (dem_hops.size() > 1) {
      std::printf(
          "  (DEM row: the mean of %zu hops stood %.0f mm apart on the bed; their standard deviations: efficiency "
          "%.3f, slip %.1f mm, sinkage %.1f mm, peak force %.0f N, pitch at take-off %.1f deg)\n",
          dem_hops.size(), kDemRepeatShift_m * 1e3,
          SpreadOf(dem_hops, [](const TracedHop& h) { return h.r.efficiency; }),
          1e3 * SpreadOf(dem_hops, [](const TracedHop& h) { return std::abs(h.r.slip_m); }),
          1e3 * SpreadOf(dem_hops, [](const TracedHop& h) { return h.r.sinkage_m; }),
          SpreadOf(dem_hops, [](const TracedHop& h) { return h.r.peak_foot_force_N; }),
          core::RadToDeg(SpreadOf(dem_hops, [](const TracedHop& h) { return h.pitch_takeoff_rad; })));
    }
    std::printf("  (foot pitch: least..most over the stance, and at take-off; + nose up, i.e. the rear end deeper)\n");
    for (const auto& [name, r] : {std::pair<const char*, const robot::HopResult&>{"fixed", rf}, {"variable", rv}}) {
      std::printf("  landing (%s): %s, pitch %.0f deg at touch-down (flight pitch rate %.2f rad/s)\n", name,
                  r.lands_upright ? "on its foot" : "NOT on its foot", core::RadToDeg(r.touchdown_pitch_rad),
                  r.takeoff_pitch_rate_radps);
    }
    const bool ordering = rv.efficiency < rf.efficiency && std::abs(rv.slip_m) > std::abs(rf.slip_m);
    std::printf("  paper's ordering (variable less efficient, more slip): %s\n",
                ordering ? "reproduced" : "NOT reproduced by this model");
    if (td) {
      // Which reduced-order model comes closer: the relative differences of the four figures, summed.
      auto distance = [&](const TracedHop& t) {
        const robot::HopResult &a = t.r, &b = td->r;
        auto rel = [](double x, double y) { return std::abs(x - y) / std::max(std::abs(y), 1e-9); };
        return rel(a.efficiency, b.efficiency) + rel(std::abs(a.slip_m), std::abs(b.slip_m)) +
               rel(a.sinkage_m, b.sinkage_m) + rel(a.peak_foot_force_N, b.peak_foot_force_N);
      };
      const double df = distance(tf), dv = distance(tv);
      std::printf(
          "  closer to the DEM: %s friction (sum of relative differences in efficiency, slip, sinkage and peak "
          "force: fixed %.2f, variable %.2f; efficiency alone: fixed %+.3f, variable %+.3f against the DEM)\n",
          df <= dv ? "fixed" : "variable", df, dv, rf.efficiency - td->r.efficiency, rv.efficiency - td->r.efficiency);
    }
    {
      std::ofstream csv(out_dir + "/table3.csv");
      csv << "condition,efficiency,slip_m,sinkage_m,peak_foot_force_N,foot_pitch_min_deg,foot_pitch_max_deg,"
             "foot_pitch_takeoff_deg,touchdown_pitch_deg,lands_upright\n";
      csv << "experiment,0.35,nan,nan,nan,nan,nan,nan,nan,nan\n";
      std::vector<std::pair<const char*, const TracedHop*>> all{{"fixed", &tf}, {"variable", &tv}};
      if (td) all.push_back({"dem", &*td});  // the mean of the DEM hops (the first one's stance trace)
      std::vector<std::string> names;
      for (std::size_t k = 0; dem_hops.size() > 1 && k < dem_hops.size(); ++k)
        names.push_back("dem_" + std::to_string(k + 1));
      for (std::size_t k = 0; k < names.size(); ++k) all.push_back({names[k].c_str(), &dem_hops[k]});
      for (const auto& [name, t] : all) {
        const robot::HopResult& r = t->r;
        csv << name << "," << core::FormatNumber(r.efficiency) << "," << core::FormatNumber(std::abs(r.slip_m)) << ","
            << core::FormatNumber(r.sinkage_m) << "," << core::FormatNumber(r.peak_foot_force_N) << ","
            << core::FormatNumber(core::RadToDeg(t->pitch_min_rad)) << ","
            << core::FormatNumber(core::RadToDeg(t->pitch_max_rad)) << ","
            << core::FormatNumber(core::RadToDeg(t->pitch_takeoff_rad)) << ","
            << core::FormatNumber(core::RadToDeg(r.touchdown_pitch_rad)) << "," << (r.lands_upright ? 1 : 0) << "\n";
      }
      std::ofstream st(out_dir + "/stance.csv");
      st << "condition,t_s,foot_pitch_deg,rear_depth_m,front_depth_m,foot_normal_N,foot_friction_N\n";
      for (const auto& [name, t] : all) {
        for (const StanceSample& x : t->stance) {
          st << name << "," << core::FormatNumber(x.t_s) << "," << core::FormatNumber(core::RadToDeg(x.pitch_rad))
             << "," << core::FormatNumber(x.rear_depth_m) << "," << core::FormatNumber(x.front_depth_m) << ","
             << core::FormatNumber(x.n_N) << "," << core::FormatNumber(x.f_N) << "\n";
        }
      }
    }
    if (!search) {
      std::printf("wrote %s/table3.csv and %s/stance.csv (no search)\n", out_dir.c_str(), out_dir.c_str());
      return 0;
    }

    // Search: kick-off angle x spring stiffness (the force profile's shape: at the same stored energy a stiffer
    // spring is wound less far, so its kick is shorter and sharper) x friction model.
    std::vector<Row> rows;
    const double e = sc.spring.stored_energy_J;
    const double k_min = 2.0 * e / std::pow(sc.stops.compression_angle_rad - sc.spring.rest_angle_rad, 2);
    std::vector<double> stiffness;
    for (double f : {1.05, 1.5, 2.5, 4.0}) stiffness.push_back(k_min * f);
    std::vector<double> angles;
    for (double a = 20.0; a <= 90.0 + 1e-9; a += 5.0) angles.push_back(a);
    std::fprintf(stderr, "[robot_table3] search: %zu angles x %zu springs x 2 friction models\n", angles.size(),
                 stiffness.size());
    for (const char* mode : {"fixed", "table"}) {
      for (double k : stiffness) {
        RobotScenario s = sc;
        s.terrain.friction.mode = mode;
        s.spring.stiffness_Nm_per_rad = k;
        robot::HopperDynamics robot(MakeHopperParams(s));
        for (double a : angles) {
          Row row{mode == std::string("table") ? "variable" : "fixed", a, k, {}};
          try {
            row.r = robot::SimulateHop(robot, core::DegToRad(a), robot::LegDrive::kSpring, std::nullopt, s.hop);
          } catch (const core::InvalidArgument& ex) {
            std::fprintf(stderr, "[robot_table3] %.0f deg, k %.1f: %s\n", a, k, ex.what());
            continue;
          }
          rows.push_back(row);
        }
      }
    }
    {
      std::ofstream csv(out_dir + "/search.csv");
      csv << "friction,angle_deg,spring_stiffness_Nm_per_rad,efficiency,jump_distance_m,landing_x_m,jump_height_m,"
             "slip_m,sinkage_m,mean_mu_eff,normal_work_J,friction_work_J,energy_used_J,took_off,"
             "takeoff_pitch_rate_radps,touchdown_pitch_deg,lands_upright\n";
      for (const Row& w : rows) {
        const auto& r = w.r;
        csv << w.friction << "," << w.angle_deg << "," << core::FormatNumber(w.stiffness) << ","
            << core::FormatNumber(r.efficiency) << "," << core::FormatNumber(r.jump_distance_m) << ","
            << core::FormatNumber(r.landing_x_m) << "," << core::FormatNumber(r.jump_height_m) << ","
            << core::FormatNumber(std::abs(r.slip_m)) << "," << core::FormatNumber(r.sinkage_m) << ","
            << core::FormatNumber(r.mean_mu_eff) << "," << core::FormatNumber(r.normal_work_J) << ","
            << core::FormatNumber(r.friction_work_J) << "," << core::FormatNumber(r.energy_used_J) << ","
            << (r.took_off ? 1 : 0) << "," << core::FormatNumber(r.takeoff_pitch_rate_radps) << ","
            << core::FormatNumber(core::RadToDeg(r.touchdown_pitch_rad)) << "," << (r.lands_upright ? 1 : 0) << "\n";
      }
    }
    for (const char* f : {"fixed", "variable"}) {
      const Row* best_eff = nullptr;
      const Row* best_jump = nullptr;
      const Row* best_upright = nullptr;  // a jump is only as long as its landing is on the foot
      std::size_t upright = 0, hops = 0;
      for (const Row& w : rows) {
        if (w.friction != f || !w.r.took_off) continue;
        ++hops;
        if (!best_eff || w.r.efficiency > best_eff->r.efficiency) best_eff = &w;
        if (!best_jump || w.r.landing_x_m > best_jump->r.landing_x_m) best_jump = &w;
        if (!w.r.lands_upright) continue;
        ++upright;
        if (!best_upright || w.r.landing_x_m > best_upright->r.landing_x_m) best_upright = &w;
      }
      if (!best_eff) continue;
      auto lands = [](const Row& w) {
        return std::string(w.r.lands_upright ? "on its foot" : "NOT on its foot") + ", pitch " +
               core::FormatShort(core::RadToDeg(w.r.touchdown_pitch_rad), 3) + " deg";
      };
      std::printf(
          "optimum (%s friction): highest efficiency %.3f at %.0f deg, spring %.1f N m/rad (lands %s); longest "
          "jump %.3f m at %.0f deg, spring %.1f N m/rad (efficiency %.3f, lands %s)\n",
          f, best_eff->r.efficiency, best_eff->angle_deg, best_eff->stiffness, lands(*best_eff).c_str(),
          best_jump->r.landing_x_m, best_jump->angle_deg, best_jump->stiffness, best_jump->r.efficiency,
          lands(*best_jump).c_str());
      if (best_upright) {
        std::printf(
            "  longest jump landing on its foot (%zu of %zu hops do): %.3f m at %.0f deg, spring %.1f N m/rad "
            "(efficiency %.3f, pitch %.0f deg at touch-down)\n",
            upright, hops, best_upright->r.landing_x_m, best_upright->angle_deg, best_upright->stiffness,
            best_upright->r.efficiency, core::RadToDeg(best_upright->r.touchdown_pitch_rad));
      } else {
        std::printf("  none of the %zu hops lands on its foot (pitch within %.0f deg of level at touch-down)\n", hops,
                    core::RadToDeg(robot::kUprightPitchRad));
      }
    }
    std::printf("wrote %s/table3.csv and %s/search.csv (%zu hops)\n", out_dir.c_str(), out_dir.c_str(), rows.size());
    if (plots) {
      std::vector<std::string> argv{"/usr/bin/python3", root + "/scripts/plot_robot_search.py", out_dir};
      if (!dem_sweep.empty()) argv.insert(argv.end(), {"--dem-sweep", dem_sweep});
      if (core::RunProgram(argv) != 0) std::fprintf(stderr, "robot_table3: plotting failed (tables are written)\n");
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "robot_table3: %s\n", e.what());
    return 1;
  }
}

int main(int argc, char** argv) {
  const int code = Run(argc, argv);
  // From a launch file: end the launch as Ctrl-C would, not by a required node's death (roslaunch's red alarm).
  if (code == 0 && granular_hopper_ros::StartedByLaunch(argc, argv)) granular_hopper_ros::EndParentLaunch(nullptr);
  return code;
}
