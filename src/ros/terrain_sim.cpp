#include "granular_hopper/ros/terrain_sim.h"

#include <cmath>

#include <rosbag/view.h>
#include <std_msgs/String.h>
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
const char* kConfigTopic = "/granular_hopper/config";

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
  RejectUnknownParams(pnh, {"config", "config_file", "bag", "replay_bag", "replay_topic", "rate", "start_time",
                            "max_trials", "world_frame", "plate_frame", "particles_rate", "end_launch"});
  TerrainSimOptions o;
  o.bag_path = GetString(pnh, "bag", "", true);
  o.replay_bag = GetString(pnh, "replay_bag", "", true);
  o.replay_topic = GetString(pnh, "replay_topic", o.replay_topic, false);
  o.rate = GetDouble(pnh, "rate", o.rate, Interval::Closed(0.0, 1e6), "");
  o.start_time_s = GetDouble(pnh, "start_time", o.start_time_s, Interval{0.0, 4.0e9, true, false}, "s");
  o.max_trials = GetInt(pnh, "max_trials", o.max_trials, 0, 1000000);
  o.particles_rate_hz = GetDouble(pnh, "particles_rate", o.particles_rate_hz, Interval::Closed(0.0, 1e6), "Hz");
  o.frames.world = GetString(pnh, "world_frame", o.frames.world, false);
  o.frames.plate = GetString(pnh, "plate_frame", o.frames.plate, false);
  o.end_launch = GetBool(pnh, "end_launch", o.end_launch);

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

TerrainSim::TerrainSim(ros::NodeHandle nh, TerrainSimOptions options)
    : nh_(nh), options_(std::move(options)), clock_(nh_, options_.rate, options_.start_time_s) {
  if (!options_.replay_bag.empty()) LoadReplay();
  // A DEM bed can take minutes to prepare the first time (then it comes from the cache): say how it goes.
  ros::WallTime last_note = ros::WallTime::now();
  backend_ = granular_hopper::MakePlateBackend(
      options_.scenario, [&last_note](const std::string& phase, double fraction, double ke_per_grain) {
        if ((ros::WallTime::now() - last_note).toSec() < 5.0) return;
        last_note = ros::WallTime::now();
        ROS_INFO("terrain_sim: preparing the bed: %s %.0f%%, kinetic energy %.3g J per grain", phase.c_str(),
                 100.0 * fraction, ke_per_grain);
      });
  if (!options_.bag_path.empty()) bag_ = std::make_unique<BagWriter>(options_.bag_path);
  topics_ = std::make_unique<PlateTopics>(nh_, options_.frames, bag_.get());
  results_ = std::make_unique<KickoffResults>(nh_, bag_.get());
  if (options_.replay_bag.empty()) {
    command_sub_ = nh_.subscribe("kickoff", 100, &TerrainSim::OnCommand, this);
  }
  ROS_INFO("terrain_sim: %s (from %s)", backend_->Describe().c_str(), options_.scenario_source.c_str());
  if (bag_) ROS_INFO("terrain_sim: recording to %s", bag_->path().c_str());
}

void TerrainSim::LoadReplay() {
  rosbag::Bag in;
  try {
    in.open(options_.replay_bag, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    throw std::runtime_error("cannot read replay bag '" + options_.replay_bag + "': " + e.what());
  }
  std::string recorded_config;
  for (const rosbag::MessageInstance& m : rosbag::View(in, rosbag::TopicQuery({kConfigTopic, options_.replay_topic}))) {
    if (m.getTopic() == kConfigTopic) {
      if (auto s = m.instantiate<std_msgs::String>(); s && recorded_config.empty()) recorded_config = s->data;
      continue;
    }
    const auto cmd = m.instantiate<granular_hopper::KickoffProfile>();
    if (!cmd) continue;
    try {
      queue_.push_back({*cmd, FromPlateMsg(*cmd), ToNanoseconds(m.getTime())});
    } catch (const core::InvalidArgument& e) {
      ROS_ERROR("terrain_sim: skipping the recorded command at %.6f s in %s: %s", m.getTime().toSec(),
                options_.replay_bag.c_str(), e.what());
    }
  }
  if (queue_.empty()) {
    throw std::runtime_error("replay bag '" + options_.replay_bag + "' holds no valid command on " +
                             options_.replay_topic);
  }
  if (options_.scenario_source.empty()) {
    if (recorded_config.empty()) {
      throw std::runtime_error("replay bag '" + options_.replay_bag + "' has no " + std::string(kConfigTopic) +
                               " and no ~config was given: the model to replay with is unknown");
    }
    options_.scenario_source = "the config recorded in '" + options_.replay_bag + "'";
    const YAML::Node recorded = core::ParseYaml(recorded_config, options_.scenario_source);
    if (recorded["robot"]) {
      throw core::ConfigError("replay bag '" + options_.replay_bag +
                              "' is a robot hop: replaying robot hops is not supported yet (plate trials only); "
                              "play the bag with `rosbag play` to look at a recorded hop");
    }
    options_.scenario = granular_hopper::LoadPlateScenario(recorded, options_.scenario_source);
  }
  ROS_INFO("terrain_sim: replaying %zu command(s) from %s", queue_.size(), options_.replay_bag.c_str());
}

void TerrainSim::OnCommand(const granular_hopper::KickoffProfile::ConstPtr& msg) {
  try {
    PendingTrial p{*msg, FromPlateMsg(*msg), std::nullopt};
    ROS_INFO("terrain_sim: accepted kick-off: %s", DescribeProfile(p.profile).c_str());
    results_->Accepted(*msg, static_cast<std::uint32_t>(queue_.size()) + (running_ ? 1 : 0), clock_.Now());
    queue_.push_back(std::move(p));
  } catch (const core::InvalidArgument& e) {
    ROS_ERROR("terrain_sim: refused kick-off command: %s", e.what());
    results_->Refused(*msg, e.what(), clock_.Now());
  }
}

void TerrainSim::RunTrial(PendingTrial pending) {
  const std::uint32_t index = trials_done_ + 1;
  std::int64_t start_ns = clock_.now_ns();
  if (pending.start_ns) {
    if (*pending.start_ns >= start_ns) {
      start_ns = *pending.start_ns;
    } else {
      ROS_WARN("terrain_sim: recorded start %.6f s is before the current sim time %.6f s; starting now",
               *pending.start_ns * 1e-9, start_ns * 1e-9);
    }
  }
  clock_.Set(start_ns);
  topics_->RecordCommand(pending.msg, ToRosTime(start_ns));
  results_->Started(pending.msg, index, clock_.Now());
  running_ = true;
  struct NotRunning {
    bool& running;
    ~NotRunning() { running = false; }
  } not_running{running_};

  const granular_hopper::SimulationConfig& sim = options_.scenario.simulation;
  core::PlateTrial trial(*backend_, pending.profile, sim.post_drive_s);
  const Eigen::Vector3d axis_W = pending.profile.Axis_W();
  const double dt = trial.TimeStep();
  const std::int64_t publish_every = std::max<std::int64_t>(1, std::llround(1.0 / (sim.publish_rate_hz * dt)));
  ROS_INFO("terrain_sim: trial %u: %s, %lld steps of %s s", index, DescribeProfile(pending.profile).c_str(),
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
    while (!trial.Done() && !StopRequested()) {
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
    results_->Failed(pending.msg, index, e.what(), clock_.Now());
    ++trials_done_;
    failed_ = true;
    return;
  }
  if (!trial.Done()) {
    ROS_WARN("terrain_sim: trial %u interrupted at t = %.4f s", index, trial.State().t_s);
    results_->Failed(pending.msg, index, "interrupted at t = " + core::FormatShort(trial.State().t_s) + " s",
                     clock_.Now());
    return;
  }
  ++trials_done_;
  LogSummary(trial, index);
  const core::HopMetrics& m = trial.Metrics();
  results_->Finished(pending.msg, index,
                     "final depth " + core::FormatShort(m.depth_m * 1e3) + " mm, peak intrusion speed " +
                         core::FormatShort(m.peak_intrusion_speed_mps) + " m/s, mean effective friction " +
                         core::FormatShort(m.mean_mu_eff),
                     clock_.Now());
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

int TerrainSim::Run() {
  clock_.Set(clock_.now_ns());
  const ros::Time start = clock_.Now();
  topics_->PublishConfig(core::EmitYaml(granular_hopper::ToYaml(options_.scenario)), start);
  const bool replay = !options_.replay_bag.empty();
  while (!StopRequested() && ros::ok()) {
    ros::spinOnce();
    if (!queue_.empty()) {
      PendingTrial next = std::move(queue_.front());
      queue_.pop_front();
      RunTrial(std::move(next));
      if (options_.max_trials > 0 && static_cast<int>(trials_done_) >= options_.max_trials) {
        LetPublishersDrain();  // the last trial's final messages, before the node exits
        break;
      }
      continue;
    }
    if (replay) break;
    if (clock_.IdleTick()) topics_->PublishTransform(clock_.Now(), backend_->State());
  }
  if (bag_) {
    bag_->Close();
    ROS_INFO("terrain_sim: wrote %zu messages to %s", bag_->count(), bag_->path().c_str());
  }
  return failed_ ? 1 : 0;
}

}  // namespace granular_hopper_ros
