// robot_table3: the paper's Table III on our robot model, and a search over kick-off angle and spring shape.
//   rosrun granular_hopper robot_table3 --out DIR [--config config/robot_rom.yaml] [--angle 60]
//                                       [--dem-sweep SWEEP.csv] [--no-plots]
// Prints the paper's figures beside ours (fixed mu 0.5 against mu(theta) from the friction table), writes
// table3.csv, search.csv (angle x spring stiffness x friction) and, unless --no-plots, tradeoff.png.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/robot_scenario.h"
#include "granular_hopper/ros/launch_end.h"
#include "tool_args.h"

namespace {

using namespace granular_hopper;

int Usage(const char* why) {
  if (why) std::fprintf(stderr, "robot_table3: %s\n", why);
  std::fprintf(stderr,
               "usage: robot_table3 --out DIR [--config robot_rom.yaml] [--angle DEG] [--dem-sweep SWEEP.csv]"
               " [--no-plots]\n");
  return 2;
}

struct Row {
  std::string friction;
  double angle_deg, stiffness;
  robot::HopResult r;
};

robot::HopResult Run(const RobotScenario& sc, double angle_deg) {
  robot::HopperDynamics robot(MakeHopperParams(sc));
  return robot::SimulateHop(robot, core::DegToRad(angle_deg), robot::LegDrive::kSpring, std::nullopt, sc.hop);
}

}  // namespace

int Run(int argc, char** argv) {
  std::string out_dir, config, dem_sweep;
  double angle_deg = std::numeric_limits<double>::quiet_NaN();
  bool plots = true;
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
      else if (a == "-h" || a == "--help") {
        Usage(nullptr);
        return 0;
      } else
        return Usage(("unknown argument '" + a + "'").c_str());
    }
    if (out_dir.empty()) return Usage("--out is required");
    const std::string root = tools::PackageRoot("config/robot_rom.yaml");
    if (config.empty()) config = root + "/config/robot_rom.yaml";
    RobotScenario sc = LoadRobotScenarioFile(config);
    if (!std::isnan(angle_deg)) {
      core::RequireIn("--angle", angle_deg, core::Interval::OpenClosed(0.0, 90.0), "deg");
      sc.kick_angle_rad = core::DegToRad(angle_deg);
    }
    angle_deg = core::RadToDeg(sc.kick_angle_rad);
    if (std::system(("mkdir -p '" + out_dir + "'").c_str()) != 0)
      throw core::InvalidArgument("cannot create " + out_dir);

    // Table III.
    RobotScenario fixed = sc, variable = sc;
    fixed.terrain.friction.mode = "fixed";
    variable.terrain.friction.mode = "table";
    const robot::HopResult rf = Run(fixed, angle_deg), rv = Run(variable, angle_deg);
    std::string table_desc;
    for (std::size_t i = 0; i < sc.terrain.friction.table_angle_deg.size(); ++i) {
      table_desc += (i ? ", " : "") + core::FormatShort(sc.terrain.friction.table_mu[i], 3) + " at " +
                    core::FormatShort(sc.terrain.friction.table_angle_deg[i], 3) + " deg";
    }
    std::printf(
        "Table III: hopping efficiency = kinetic energy after take-off / energy used (kick at %.0f deg, "
        "%.2f kg robot, %.0f J spring)\n",
        angle_deg, MakeHopperParams(sc).model.TotalMass(), sc.spring.stored_energy_J);
    std::printf("  %-26s %10s %10s %12s %12s   %s\n", "condition", "paper", "ours", "slip [mm]", "sinkage [mm]",
                "friction");
    std::printf("  %-26s %10s %10s %12s %12s   %s\n", "experiment", "0.35+-0.01", "-", "-", "-", "(paper's robot)");
    std::printf("  %-26s %10.2f %10.3f %12.1f %12.1f   mu = %.2f\n", "sim. (fixed coefficient)", 0.46, rf.efficiency,
                std::abs(rf.slip_m) * 1e3, rf.sinkage_m * 1e3, sc.terrain.friction.mu);
    std::printf("  %-26s %10.2f %10.3f %12.1f %12.1f   mu(theta): %s\n", "sim. (variable coefficient)", 0.31,
                rv.efficiency, std::abs(rv.slip_m) * 1e3, rv.sinkage_m * 1e3, table_desc.c_str());
    for (const auto& [name, r] : {std::pair<const char*, const robot::HopResult&>{"fixed", rf}, {"variable", rv}}) {
      std::printf("  landing (%s): %s, pitch %.0f deg at touch-down (flight pitch rate %.2f rad/s)\n", name,
                  r.lands_upright ? "on its foot" : "NOT on its foot", core::RadToDeg(r.touchdown_pitch_rad),
                  r.takeoff_pitch_rate_radps);
    }
    const bool ordering = rv.efficiency < rf.efficiency && std::abs(rv.slip_m) > std::abs(rf.slip_m);
    std::printf("  paper's ordering (variable less efficient, more slip): %s\n",
                ordering ? "reproduced" : "NOT reproduced by this model");
    {
      std::ofstream csv(out_dir + "/table3.csv");
      csv << "condition,efficiency,slip_m,sinkage_m,touchdown_pitch_deg,lands_upright\n";
      csv << "experiment,0.35,nan,nan,nan,nan\n";
      for (const auto& [name, r] : {std::pair<const char*, const robot::HopResult&>{"fixed", rf}, {"variable", rv}}) {
        csv << name << "," << core::FormatNumber(r.efficiency) << "," << core::FormatNumber(std::abs(r.slip_m)) << ","
            << core::FormatNumber(r.sinkage_m) << "," << core::FormatNumber(core::RadToDeg(r.touchdown_pitch_rad))
            << "," << (r.lands_upright ? 1 : 0) << "\n";
      }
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
      std::string cmd = "/usr/bin/python3 '" + root + "/scripts/plot_robot_search.py' '" + out_dir + "'";
      if (!dem_sweep.empty()) cmd += " --dem-sweep '" + dem_sweep + "'";
      if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "robot_table3: plotting failed (tables are written)\n");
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
