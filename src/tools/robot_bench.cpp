// robot_bench: wall time of one whole robot hop on the ROM (release, stance, take-off, flight, touch-down), one
// core. Two cases: the same kick repeated (the linkage table is reused) and a new kick angle every hop (as an
// angle search or a diagnosis fit calls it; the table is rebuilt). The last line is rom_hop_ms=<x>, the latter.
//   rosrun granular_hopper robot_bench [--config robot_rom.yaml] [--hops 400]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/robot_scenario.h"
#include "tool_args.h"

int main(int argc, char** argv) {
  using namespace granular_hopper;
  std::string config;
  int hops = 400;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (tools::IsRosRemapArg(a)) continue;
    if (a == "--config" && i + 1 < argc)
      config = argv[++i];
    else if (a == "--hops" && i + 1 < argc)
      hops = std::max(10, std::atoi(argv[++i]));
    else {
      std::fprintf(stderr, "usage: robot_bench [--config robot_rom.yaml] [--hops N]\n");
      return 2;
    }
  }
  try {
    if (config.empty()) config = tools::PackageRoot("config/robot_rom.yaml") + "/config/robot_rom.yaml";
    const RobotScenario sc = LoadRobotScenarioFile(config);
    robot::HopperDynamics robot(MakeHopperParams(sc));
    auto median_ms = [&](bool vary) {
      std::vector<double> ms;
      for (int i = 0; i < hops; ++i) {
        const double angle = vary ? core::DegToRad(30.0 + (i % 60)) : sc.kick_angle_rad;
        const auto t0 = std::chrono::steady_clock::now();
        const robot::HopResult r = robot::SimulateHop(robot, angle, robot::LegDrive::kSpring, std::nullopt, sc.hop);
        ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
        if (!r.took_off) std::fprintf(stderr, "robot_bench: no take-off at %.0f deg\n", core::RadToDeg(angle));
      }
      std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
      return ms[ms.size() / 2];
    };
    const robot::HopResult one =
        robot::SimulateHop(robot, sc.kick_angle_rad, robot::LegDrive::kSpring, std::nullopt, sc.hop);
    const double same = median_ms(false), varied = median_ms(true);
    std::printf("robot hop on the ROM (dt %g s, %d foot segments): stance %.1f ms + settle %.1f ms = %ld steps\n",
                sc.dt_s, sc.foot.segments, one.takeoff_time_s * 1e3, sc.hop.flight_settle_s * 1e3,
                std::lround((one.takeoff_time_s + sc.hop.flight_settle_s) / sc.dt_s));
    std::printf("  same kick repeated:      %.3f ms per hop (%.0f hops/s)\n", same, 1e3 / same);
    std::printf("  new angle every hop:     %.3f ms per hop (%.0f hops/s), target < 2 ms\n", varied, 1e3 / varied);
    std::printf("rom_hop_ms=%.3f\n", varied);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "robot_bench: %s\n", e.what());
    return 1;
  }
}
