#include "granular_hopper/ros/terrain_sim.h"
#include "granular_hopper/core/stop.h"

#include <cmath>
#include <set>

#include <xmlrpcpp/XmlRpcValue.h>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/yaml_reader.h"
#include "granular_hopper/ros/conversions.h"
#include "granular_hopper/ros/params.h"
#include "granular_hopper/ros/xmlrpc_yaml.h"

namespace granular_hopper_ros {

using core::FormatNumber;
using core::Interval;

namespace {

constexpr double kProgressPeriodS = 2.0;  // wall seconds between progress lines of a long trial

std::string DescribeProfile(const core::KickoffProfile& p) {
  const std::string angle = FormatNumber(std::round(core::RadToDeg(p.angle_rad()) * 1000.0) / 1000.0) + " deg";
  if (p.IsSampled()) {
    return "sampled profile, " + std::to_string(p.times_s().size()) + " samples, peak " + FormatNumber(p.f_max_N()) +
           " N, until " + FormatNumber(p.DriveEnd()) + " s, at " + angle;
  }
  return "half sine Fmax " + FormatNumber(p.f_max_N()) + " N, t_end " + FormatNumber(p.t_end_s()) + " s, at " + angle;
}

}  // namespace

TerrainSimOptions ReadTerrainSimOptions(const ros::NodeHandle& pnh) {
  std::set<std::string> known = TrialServerParams();
  known.insert({"config", "config_file", "replay_bag", "replay_topic", "world_frame", "plate_frame", "particles_rate"});
  RejectUnknownParams(pnh, known);
  TerrainSimOptions o;
  o.server = ReadTrialServerOptions(pnh);
  o.replay_bag = GetString(pnh, "replay_bag", "", true);
  o.replay_topic = GetString(pnh, "replay_topic", o.replay_topic, false);
  o.particles_rate_hz = GetDouble(pnh, "particles_rate", o.particles_rate_hz, Interval::Closed(0.0, 1e6), "Hz");
  o.frames.world = GetString(pnh, "world_frame", o.frames.world, false);
  o.frames.plate = GetString(pnh, "plate_frame", o.frames.plate, false);

  const std::string config_file = GetString(pnh, "config_file", "", true);
  XmlRpc::XmlRpcValue tree;
  if (pnh.getParam("config", tree)) {
    o.scenario_source = "parameter " + pnh.resolveName("config");
    o.scenario = granular_hopper::LoadPlateScenario(ToYaml(tree), o.scenario_source);
  } else if (!config_file.empty()) {
    o.scenario_source = "'" + config_file + "'";
    o.scenario = granular_hopper::LoadPlateScenarioFile(config_file);
  } else if (!o.replay_bag.empty()) {
    o.scenario_source = "";  // taken from the replayed bag
  } else {
    o.scenario_source = "built-in defaults";
  }
  return o;
}

std::vector<QueuedCommand> LoadPlateReplay(TerrainSimOptions& o) {
  ReplayLog log = ReadReplayBag(o.replay_bag, o.replay_topic);
  if (log.commands.empty()) {
    throw std::runtime_error("replay bag '" + o.replay_bag + "' holds no command on " + o.replay_topic);
  }
  if (o.scenario_source.empty()) {
    if (log.config_yaml.empty()) {
      throw std::runtime_error("replay bag '" + o.replay_bag +
                               "' has no /granular_hopper/config and no ~config was given: the model to replay with "
                               "is unknown");
    }
    o.scenario_source = "the config recorded in '" + o.replay_bag + "'";
    const YAML::Node recorded = core::ParseYaml(log.config_yaml, o.scenario_source);
    if (recorded["robot"]) {
      // The node replays a robot bag in robot mode (HasRobotConfig reads the bag); a plate replay cannot run it.
      throw core::ConfigError("replay bag '" + o.replay_bag +
                              "' is a robot hop, and this simulator was started for plate trials; give no ~config "
                              "(the bag's own is used) or a robot config");
    }
    o.scenario = granular_hopper::LoadPlateScenario(recorded, o.scenario_source);
  }
  return std::move(log.commands);
}

TerrainSim::TerrainSim(ros::NodeHandle nh, TerrainSimOptions options, SimClock& clock)
    : nh_(nh), options_(std::move(options)), clock_(clock) {
  backend_ = granular_hopper::MakePlateBackend(options_.scenario, BedPreparationLog());
  ROS_INFO("terrain_sim: %s (from %s)", backend_->Describe().c_str(), options_.scenario_source.c_str());
  if (!options_.scenario.defaulted_sections.empty()) {
    ROS_WARN("terrain_sim: %s: %s", options_.scenario_source.c_str(),
             granular_hopper::DefaultedSectionsNote(options_.scenario.defaulted_sections).c_str());
  }
}

void TerrainSim::Advertise(ros::NodeHandle& nh, BagWriter* bag) {
  topics_ = std::make_unique<PlateTopics>(nh, options_.frames, bag);
}

std::string TerrainSim::Check(const granular_hopper::KickoffProfile& msg) const {
  const core::KickoffProfile profile = FromPlateMsg(msg);
  const granular_hopper::SimulationConfig& sim = options_.scenario.simulation;
  core::TrialSteps(profile, sim.post_drive_s, backend_->TimeStep(), sim.max_steps);
  return DescribeProfile(profile);
}

std::string TerrainSim::ConfigYaml() const { return core::EmitYaml(granular_hopper::ToYaml(options_.scenario)); }

void TerrainSim::PublishIdle(const ros::Time& stamp) { topics_->PublishTransform(stamp, backend_->State()); }

TrialEnd TerrainSim::Run(const granular_hopper::KickoffProfile& msg, std::uint32_t index,
                         const std::function<void()>& started) {
  const core::KickoffProfile profile = FromPlateMsg(msg);  // checked when it was accepted
  const std::int64_t start_ns = clock_.now_ns();
  started();

  const granular_hopper::SimulationConfig& sim = options_.scenario.simulation;
  core::PlateTrial trial(*backend_, profile, sim.post_drive_s, sim.max_steps);
  const Eigen::Vector3d axis_W = profile.Axis_W();
  const double dt = trial.TimeStep();
  const std::int64_t publish_every = std::max<std::int64_t>(1, std::llround(1.0 / (sim.publish_rate_hz * dt)));
  ROS_INFO("terrain_sim: trial %u: %s, %lld steps of %s s", index, DescribeProfile(profile).c_str(),
           static_cast<long long>(trial.TotalSteps()), core::FormatShort(dt).c_str());

  clock_.StartPacing();
  const ros::WallTime wall_start = ros::WallTime::now();
  ros::WallTime last_progress = wall_start;
  const bool with_grains = backend_->Grains().size() > 0 && options_.particles_rate_hz > 0.0;
  const std::int64_t grains_period_ns = with_grains ? SecondsToNanoseconds(1.0 / options_.particles_rate_hz) : 0;
  std::int64_t next_grains_ns = start_ns;
  auto publish = [&](bool final) {
    const ros::Time stamp = clock_.Now();
    topics_->PublishState(stamp, trial.State(), axis_W, trial.Metrics(), index, final);
    if (with_grains && (clock_.now_ns() >= next_grains_ns || final)) {
      topics_->PublishParticles(stamp, backend_->Grains(), trial.State());
      next_grains_ns = clock_.now_ns() + grains_period_ns;
    }
  };
  publish(false);
  try {
    while (!trial.Done() && !core::StopRequested()) {
      trial.StepUntil(trial.StepIndex() + publish_every);
      // Stamps from the step count, rounded once, so a replay reproduces them exactly.
      const std::int64_t now_ns = start_ns + std::llround(static_cast<double>(trial.StepIndex()) * dt * 1e9);
      clock_.PaceTo(now_ns);
      clock_.Set(now_ns);
      publish(trial.Done());
      ros::spinOnce();  // commands that arrive now wait in the queue
      const ros::WallTime wall = ros::WallTime::now();
      if ((wall - last_progress).toSec() > kProgressPeriodS) {
        last_progress = wall;
        const double frac = static_cast<double>(trial.StepIndex()) / static_cast<double>(trial.TotalSteps());
        const double eta = (wall - wall_start).toSec() * (1.0 - frac) / std::max(frac, 1e-9);
        ROS_INFO("terrain_sim: trial %u: t = %.4f s of %.4f s (%.0f%%), ETA %.0f s", index, trial.State().t_s,
                 static_cast<double>(trial.TotalSteps()) * dt, 100.0 * frac, eta);
      }
    }
  } catch (const core::SimulationError& e) {
    ROS_ERROR("terrain_sim: trial %u stopped: %s", index, e.what());
    publish(true);
    return {TrialEnd::Kind::kFailed, e.what()};
  }
  if (!trial.Done()) {
    ROS_WARN("terrain_sim: trial %u interrupted at t = %.4f s", index, trial.State().t_s);
    return {TrialEnd::Kind::kInterrupted, "interrupted at t = " + core::FormatShort(trial.State().t_s) + " s"};
  }
  LogSummary(trial, index);
  const core::HopMetrics& m = trial.Metrics();
  return {TrialEnd::Kind::kFinished, "final depth " + core::FormatShort(m.depth_m * 1e3) +
                                         " mm, peak intrusion speed " + core::FormatShort(m.peak_intrusion_speed_mps) +
                                         " m/s, mean effective friction " + core::FormatShort(m.mean_mu_eff)};
}

void TerrainSim::LogSummary(const core::PlateTrial& trial, std::uint32_t index) const {
  const core::HopMetrics& m = trial.Metrics();
  ROS_INFO("hop summary, trial %u (%s):", index, DescribeProfile(trial.Profile()).c_str());
  ROS_INFO("  final depth              %8.2f mm vertical, %.2f mm along the axis", m.depth_m * 1e3,
           m.axis_travel_m * 1e3);
  ROS_INFO("  peak intrusion speed     %8.3f m/s at t = %.4f s", m.peak_intrusion_speed_mps, m.peak_speed_time_s);
  ROS_INFO("  mean effective friction  %8.3f (eq. 3, load-weighted over the drive)", m.mean_mu_eff);
  ROS_INFO("  slip along the surface   %8.2f mm", m.slip_m * 1e3);
  if (std::isnan(m.added_mass_kg)) {
    ROS_INFO("  added mass               n/a (this terrain model has no co-moving grain mass)");
  } else {
    ROS_INFO("  added mass (estimate)    %8.3f kg", m.added_mass_kg);
  }
}

}  // namespace granular_hopper_ros
