// robot_bench: wall time of one whole robot hop on the ROM (release, stance, take-off, flight, touch-down), one
// core. Two cases: the same kick repeated (the linkage table is reused) and a new kick angle every hop (as an
// angle search or a diagnosis fit calls it; the table is rebuilt). The last line is rom_hop_ms=<x>, the latter.
//   rosrun granular_hopper robot_bench [--config robot_rom.yaml] [--hops 400]
// With --dem CONFIG (a robot config with backend: dem) it times the robot's stance on the DEM bed instead, in
// particle-steps per second, next to the plate intrusion's on the same bed (the dem section's bed with the paper's
// 150 x 50 x 10 mm plate, 90 deg, 500 N half sine, as many steps as the stance). The last line is
// robot_dem_coupling_cost=<x>: the share of the stance's wall time spent outside the grains' steps (the robot's
// dynamics and the hand-over of the foot's pose and the bed's wrench at every step).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/plate_scenario.h"
#include "granular_hopper/robot_scenario.h"
#include "tool_args.h"

namespace {

using namespace granular_hopper;

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// The bed, timed: what the grains' steps take, so that the rest of a coupled step (the robot's dynamics and the
// hand-over of pose and wrench) can be told apart.
class TimedBed final : public robot::FootBed {
 public:
  explicit TimedBed(std::unique_ptr<robot::FootBed> bed) : bed_(std::move(bed)) {}
  void Reset(const robot::FootMotion& pose) override { bed_->Reset(pose); }
  void Advance(const robot::FootMotion& at_end) override {
    const auto t0 = std::chrono::steady_clock::now();
    bed_->Advance(at_end);
    seconds_ += Seconds(t0);
  }
  const robot::FootLoad& Load() const override { return bed_->Load(); }
  double TimeStep() const override { return bed_->TimeStep(); }
  double SettleTimeMax() const override { return bed_->SettleTimeMax(); }
  std::unique_ptr<robot::FootBed> Clone() const override {
    return std::make_unique<TimedBed>(bed_->Clone());  // a clone starts its own count
  }
  std::string Describe() const override { return bed_->Describe(); }
  core::ParticleView Grains() const override { return bed_->Grains(); }
  double AddedMass() const override { return bed_->AddedMass(); }
  double seconds() const { return seconds_; }

 private:
  std::unique_ptr<robot::FootBed> bed_;
  double seconds_ = 0.0;
};

int BenchDem(const std::string& config) {
  const RobotScenario sc = LoadRobotScenarioFile(config);
  if (sc.backend != "dem") throw core::InvalidArgument("--dem " + config + ": its backend is not dem");
  std::fprintf(stderr, "[robot_bench] the bed (cached after its first preparation), then the robot settling on it\n");
  auto t0 = std::chrono::steady_clock::now();
  robot::HopperParams params = MakeHopperParams(sc);
  auto bed = std::make_unique<TimedBed>(MakeFootBed(sc, params.model));
  auto robot = std::make_unique<robot::HopperDynamics>(std::move(params), std::move(bed));
  robot->Stand(sc.kick_angle_rad - M_PI / 2);
  const double settle_wall = Seconds(t0);
  const std::size_t grains = robot->bed()->Grains().size();
  robot::Hop hop(*robot, sc.kick_angle_rad, robot::LegDrive::kSpring, std::nullopt, sc.hop);
  // The stand kept for this angle was cloned into the robot: its bed's clock starts at zero here.
  const double bed_before = static_cast<const TimedBed*>(robot->bed())->seconds();
  // Every coupled step of the hop: the stance (with any touch again before the flight is clear) and the settle after
  // take-off; the ballistic flight after that is closed-form.
  std::int64_t steps = 0;
  t0 = std::chrono::steady_clock::now();
  while (!hop.Done()) {
    hop.Step();
    ++steps;
  }
  const double stance_wall = Seconds(t0);
  const double in_bed = static_cast<const TimedBed*>(robot->bed())->seconds() - bed_before;
  const double robot_rate = static_cast<double>(steps) * grains / stance_wall;
  std::printf("robot on the DEM bed (%s)\n", robot->bed()->Describe().c_str());
  std::printf("  settle: %.3f s of sim time in %.1f s wall\n", robot->settle_time_s(), settle_wall);
  std::printf(
      "  stance %.4f s and the settle after take-off %.4f s of sim time: %lld coupled steps in %.2f s wall: %.4g "
      "particle-steps/s\n",
      hop.result().takeoff_time_s, sc.hop.flight_settle_s, static_cast<long long>(steps), stance_wall, robot_rate);
  std::printf("  of which the grains' steps %.2f s, the robot and the coupling %.3f s (%.2f %%)\n", in_bed,
              stance_wall - in_bed, 100.0 * (stance_wall - in_bed) / stance_wall);
  // The plate intrusion on the same bed, as many steps into the drive.
  dem::DemPlateConfig pc = MakeDemBedConfig(sc.dem, sc.gravity_mps2, sc.dt_given ? sc.dt_s : 0.0);
  dem::DemPlate plate(pc);
  plate.Reset(M_PI / 2);
  const core::KickoffProfile drive = core::KickoffProfile::HalfSine(500.0, 0.1, M_PI / 2);
  t0 = std::chrono::steady_clock::now();
  for (std::int64_t k = 0; k < steps; ++k) plate.Step(drive.Force(static_cast<double>(k) * plate.TimeStep()));
  const double plate_wall = Seconds(t0);
  const double plate_rate = static_cast<double>(steps) * grains / plate_wall;
  std::printf("  plate intrusion, same bed and step count (90 deg, 500 N, 0.1 s): %.2f s wall: %.4g particle-steps/s\n",
              plate_wall, plate_rate);
  // The rates differ also because the stance stirs the bed more than the plate's first steps do (more contacts,
  // more neighbour-list rebuilds); the robot's own share of the stance's wall time is the coupling's cost.
  std::printf("  stance against plate rate: %.3f\n", robot_rate / plate_rate);
  const double cost = (stance_wall - in_bed) / stance_wall;
  std::printf("  coupling the robot costs %.2f %% of the stance's wall time (target < 10 %%)\n", 100.0 * cost);
  std::printf("robot_dem_coupling_cost=%.4f\n", cost);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config, dem_config;
  int hops = 400;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (tools::IsRosRemapArg(a)) continue;
    if (a == "--config" && i + 1 < argc)
      config = argv[++i];
    else if (a == "--dem" && i + 1 < argc)
      dem_config = argv[++i];
    else if (a == "--hops" && i + 1 < argc)
      hops = std::max(10, std::atoi(argv[++i]));
    else {
      std::fprintf(stderr, "usage: robot_bench [--config robot_rom.yaml] [--hops N] | --dem robot_dem.yaml\n");
      return 2;
    }
  }
  try {
    if (!dem_config.empty()) return BenchDem(dem_config);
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
