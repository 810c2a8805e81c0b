#include "granular_hopper/ros/hopper_sim.h"
#include "granular_hopper/core/stop.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <ros/callback_queue.h>
#include <ros/master.h>
#include <ros/network.h>
#include <ros/package.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <xmlrpcpp/XmlRpcClient.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/yaml_reader.h"
#include "granular_hopper/robot/foot_bed.h"
#include "granular_hopper/ros/conversions.h"
#include "granular_hopper/ros/params.h"
#include "granular_hopper/ros/xmlrpc_yaml.h"

namespace granular_hopper_ros {

using core::FormatNumber;
using core::Interval;

namespace {

constexpr int kMaxConsecutiveMisses = 3;  // lockstep: then the controller is taken as gone for the rest of the hop
// Lockstep: an answer this late has the controller's node asked whether it still runs [s of wall time].
constexpr double kLivenessCheckS = 0.1;

// Whether a node the master lists as publishing `topic` still answers on its XML-RPC API. A killed process leaves
// its registration behind, and roscpp keeps a dropped link (to retry it), so neither the master nor the subscriber
// says that the publisher is gone; its API refuses the connection at once. True when the master cannot be asked, or
// a publisher runs on another machine.
bool AnyPublisherAlive(const std::string& topic) {
  XmlRpc::XmlRpcValue args, result, state;
  args[0] = ros::this_node::getName();
  if (!ros::master::execute("getSystemState", args, result, state, false)) return true;
  XmlRpc::XmlRpcValue& publishers = state[0];
  for (int i = 0; i < publishers.size(); ++i) {
    if (static_cast<std::string>(publishers[i][0]) != topic) continue;
    for (int j = 0; j < publishers[i][1].size(); ++j) {
      XmlRpc::XmlRpcValue lookup, lookup_result, uri;
      lookup[0] = ros::this_node::getName();
      lookup[1] = publishers[i][1][j];
      if (!ros::master::execute("lookupNode", lookup, lookup_result, uri, false)) continue;
      std::string host;
      std::uint32_t port = 0;
      if (!ros::network::splitURI(static_cast<std::string>(uri), host, port)) continue;
      // Only a node on this machine is asked: its dead port refuses at once, where an unreachable host would block
      // the hop for a TCP timeout. One elsewhere is taken as alive.
      if (host != "localhost" && host.rfind("127.", 0) != 0 && host != ros::network::getHost()) return true;
      XmlRpc::XmlRpcClient client(host.c_str(), static_cast<int>(port), "/");
      XmlRpc::XmlRpcValue pid_args, pid;
      pid_args[0] = ros::this_node::getName();
      if (client.execute("getPid", pid_args, pid) && !client.isFault()) return true;
    }
  }
  return false;
}

robot::LegDrive ConfiguredDrive(const granular_hopper::RobotScenario& sc) {
  return sc.drive == "profile" ? robot::LegDrive::kForceProfile : robot::LegDrive::kSpring;
}

std::string DescribeKickoff(const granular_hopper::KickoffProfile& msg, robot::LegDrive drive) {
  const std::string angle = FormatNumber(std::round(core::RadToDeg(msg.angle) * 1000.0) / 1000.0) + " deg";
  if (drive == robot::LegDrive::kSpring) return "spring release at " + angle;
  if (!msg.times.empty())
    return "leg actuator, sampled profile of " + std::to_string(msg.times.size()) + " samples, at " + angle;
  return "leg actuator, half sine Fmax " + FormatNumber(msg.f_max) + " N, t_end " + FormatNumber(msg.t_end) +
         " s, at " + angle;
}

// One line for /kickoff_result.
std::string HopSummary(const robot::HopResult& r, robot::RobotPhase end) {
  if (!r.took_off) return "no take-off: sinkage " + core::FormatShort(r.sinkage_m * 1e3) + " mm";
  std::string s = "efficiency " + core::FormatShort(r.efficiency, 3) + ", take-off " +
                  core::FormatShort(r.takeoff_velocity_mps.norm(), 3) + " m/s at " +
                  core::FormatShort(core::RadToDeg(r.takeoff_angle_rad), 3) + " deg";
  if (end != robot::RobotPhase::kLanded) return s;
  const std::string pitch = core::FormatShort(core::RadToDeg(r.touchdown_pitch_rad), 3) + " deg";
  return s + (r.lands_upright
                  ? ", lands on its foot " + core::FormatShort(r.landing_x_m, 3) + " m ahead (pitch " + pitch + ")"
                  : ", lands NOT on its foot (pitch " + pitch + " at touch-down)");
}

// The model recorded in a replay bag ("" if it cannot be read or holds none).
std::string RecordedConfig(const ros::NodeHandle& pnh) {
  std::string bag;
  if (!pnh.getParam("replay_bag", bag) || bag.empty()) return "";
  try {
    return ReadReplayBag(bag, "/kickoff").config_yaml;
  } catch (const std::exception&) {
    return "";  // the plate's replay reports what is wrong with the bag
  }
}

}  // namespace

bool HasRobotConfig(const ros::NodeHandle& pnh) {
  XmlRpc::XmlRpcValue tree;
  if (pnh.getParam("config", tree)) {
    return tree.getType() == XmlRpc::XmlRpcValue::TypeStruct && tree.hasMember("robot");
  }
  std::string file;
  try {
    if (pnh.getParam("config_file", file) && !file.empty()) return static_cast<bool>(core::LoadYamlFile(file)["robot"]);
    const std::string recorded = RecordedConfig(pnh);
    return !recorded.empty() && core::ParseYaml(recorded, "the replay bag's config")["robot"];
  } catch (const std::exception&) {
    return false;  // the plate loader reports what is wrong with the file
  }
}

std::vector<QueuedCommand> LoadRobotReplay(const HopperSimOptions& o, std::vector<RecordedLegCommand>* legs) {
  ReplayLog log = ReadReplayBag(o.replay_bag, "/kickoff");
  if (log.commands.empty()) throw std::runtime_error("replay bag '" + o.replay_bag + "' holds no command on /kickoff");
  rosbag::Bag in;
  in.open(o.replay_bag, rosbag::bagmode::Read);  // readable: ReadReplayBag has just read it
  for (const rosbag::MessageInstance& m : rosbag::View(in, rosbag::TopicQuery(std::string("/hopper/leg_command")))) {
    const auto c = m.instantiate<granular_hopper::LegCommand>();
    if (!c) continue;
    // Checked as live commands are; a bad recorded one is skipped, not fatal.
    try {
      FromMsg(*c, o.max_leg_force_N);
      legs->push_back({ToNanoseconds(m.getTime()), *c});
    } catch (const core::InvalidArgument& e) {
      ROS_ERROR("terrain_sim: skipping the recorded leg command at %.6f s in %s: %s", m.getTime().toSec(),
                o.replay_bag.c_str(), e.what());
    }
  }
  return std::move(log.commands);
}

HopperSimOptions ReadHopperSimOptions(const ros::NodeHandle& pnh) {
  std::set<std::string> known = TrialServerParams();
  known.insert({"config", "config_file", "replay_bag", "world_frame", "tf_prefix", "lockstep", "control_period",
                "command_timeout", "max_leg_force", "particles_rate"});
  RejectUnknownParams(pnh, known);
  HopperSimOptions o;
  o.server = ReadTrialServerOptions(pnh);
  o.lockstep = GetBool(pnh, "lockstep", o.lockstep);
  o.control_period_s = GetDouble(pnh, "control_period", o.control_period_s, Interval{0.0, 1.0, true, false}, "s");
  o.command_timeout_s = GetDouble(pnh, "command_timeout", o.command_timeout_s, Interval{0.0, 3600.0, true, false}, "s");
  o.max_leg_force_N = GetDouble(pnh, "max_leg_force", o.max_leg_force_N, Interval::Positive(), "N");
  o.world_frame = GetString(pnh, "world_frame", o.world_frame, false);
  o.tf_prefix = GetString(pnh, "tf_prefix", o.tf_prefix, true);
  o.particles_rate_hz = GetDouble(pnh, "particles_rate", o.particles_rate_hz, Interval::Closed(0.0, 1e6), "Hz");

  o.replay_bag = GetString(pnh, "replay_bag", "", true);
  XmlRpc::XmlRpcValue tree;
  const std::string config_dir = ros::package::getPath("granular_hopper") + "/config";
  if (pnh.getParam("config", tree)) {
    o.scenario_source = "parameter " + pnh.resolveName("config");
    // A config loaded with rosparam has no file: a relative URDF path is taken from the package's config/.
    o.scenario = granular_hopper::LoadRobotScenario(ToYaml(tree), o.scenario_source, config_dir);
  } else if (!pnh.hasParam("config_file") && !o.replay_bag.empty()) {
    o.scenario_source = "the config recorded in '" + o.replay_bag + "'";
    o.scenario = granular_hopper::LoadRobotScenario(core::ParseYaml(RecordedConfig(pnh), o.scenario_source),
                                                    o.scenario_source, config_dir);
  } else {
    const std::string file = GetString(pnh, "config_file", "", false);
    o.scenario_source = "'" + file + "'";
    o.scenario = granular_hopper::LoadRobotScenarioFile(file);
  }
  if (o.control_period_s < o.scenario.dt_s) {
    throw core::ConfigError("parameter " + pnh.resolveName("control_period") + " = " +
                            FormatNumber(o.control_period_s) +
                            " s is shorter than the physics step dt = " + FormatNumber(o.scenario.dt_s) +
                            " s; expected at least one step (it is rounded to a "
                            "whole number of steps)");
  }
  return o;
}

HopperSim::HopperSim(ros::NodeHandle nh, HopperSimOptions options, SimClock& clock)
    : nh_(nh), options_(std::move(options)), clock_(clock) {
  robot_ = granular_hopper::MakeHopper(options_.scenario, BedPreparationLog());
  const std::string terrain =
      robot_->bed() ? "with its foot on the " + robot_->bed()->Describe() : std::string("on the reduced-order terrain");
  ROS_INFO("terrain_sim: hopping robot, %.3f kg, %s drive, %s (from %s)", robot_->TotalMass(),
           options_.scenario.drive.c_str(), terrain.c_str(), options_.scenario_source.c_str());
  if (!options_.scenario.defaulted_sections.empty()) {
    ROS_WARN("terrain_sim: %s: %s", options_.scenario_source.c_str(),
             granular_hopper::DefaultedSectionsNote(options_.scenario.defaulted_sections).c_str());
  }
  if (robot_->bed()) {
    auto last_note = std::make_shared<ros::WallTime>(ros::WallTime::now());
    robot_->SetSettleProgress([last_note](double settled_s, double max_s) {
      if ((ros::WallTime::now() - *last_note).toSec() < 5.0) return;
      *last_note = ros::WallTime::now();
      ROS_INFO("terrain_sim: the robot settles on the bed: %.3f s of at most %.3f s (sim time)", settled_s, max_s);
    });
  }
  // Stand at the default angle now: a default that puts the foot above the surface stops the node here.
  robot_->Stand(options_.scenario.kick_angle_rad - M_PI / 2);
  if (robot_->bed()) {
    const double weight = robot_->TotalMass() * options_.scenario.gravity_mps2;
    ROS_INFO("terrain_sim: the robot stands on the bed after %.3f s: foot force %.2f N for its weight %.2f N",
             robot_->settle_time_s(), robot_->contact().n_N, weight);
    if (robot_->settle_time_s() >= robot_->bed()->SettleTimeMax()) {
      ROS_WARN(
          "terrain_sim: the robot did not come to rest on the bed within dem.rest_time_max = %.3f s (its foot "
          "carries %.1f %% of its weight); its hops start from there; a longer rest_time_max lets it settle",
          robot_->bed()->SettleTimeMax(), 100.0 * robot_->contact().n_N / weight);
    }
  }
  if (!options_.replay_bag.empty() && options_.lockstep) {
    ROS_WARN("terrain_sim: a replay takes its leg commands from the bag; lockstep is off");
    options_.lockstep = false;
  }
  if (options_.lockstep) {
    ROS_INFO("terrain_sim: lockstep with the controller every %.4g s (physics dt %.3g s), command timeout %.3g s",
             options_.control_period_s, robot_->dt_s(), options_.command_timeout_s);
  }
}

void HopperSim::Advertise(ros::NodeHandle& nh, BagWriter* bag) {
  topics_ = std::make_unique<RobotTopics>(
      nh, MakeRobotFrameIds(robot_->params().model, options_.world_frame, options_.tf_prefix), robot_->params().model,
      bag, robot_->bed() != nullptr, robot_->params().gravity_mps2);
  if (options_.replay_bag.empty()) leg_sub_ = nh.subscribe("hopper/leg_command", 1000, &HopperSim::OnLegCommand, this);
}

void HopperSim::ReplayLegCommands(std::vector<RecordedLegCommand> legs) {
  replay_legs_.emplace(legs.begin(), legs.end());
}

void HopperSim::ApplyRecordedLegCommands() {
  // As live, where a command is recorded at the control tick it arrived at and applies from that tick on.
  while (!replay_legs_->empty() && replay_legs_->front().applied_ns <= clock_.now_ns()) {
    const RecordedLegCommand c = replay_legs_->front();
    replay_legs_->pop_front();
    if (ToRosTime(c.applied_ns) < hop_start_) continue;  // answered a state after the hop's stance
    held_command_N_ = c.msg.leg_force;
    topics_->RecordLegCommand(c.msg, clock_.Now());
  }
}

std::string HopperSim::Check(const granular_hopper::KickoffProfile& msg) const {
  return DescribeKickoff(msg, RobotKickoffFromMsg(msg, ConfiguredDrive(options_.scenario)).drive);
}

std::string HopperSim::ConfigYaml() const { return core::EmitYaml(granular_hopper::ToYaml(options_.scenario)); }

void HopperSim::PublishIdle(const ros::Time& stamp) {
  topics_->PublishPose(stamp, robot::SampleOf(*robot_, robot::RobotPhase::kStanding));
}

void HopperSim::OnLegCommand(const granular_hopper::LegCommand::ConstPtr& msg) {
  controller_gone_ = false;  // it (or another) is back
  try {
    const double force = FromMsg(*msg, options_.max_leg_force_N);
    // A late answer to an earlier hop (or to its flight) must not reach into this one.
    if (msg->header.stamp < hop_start_) return;
    held_command_N_ = force;
    topics_->RecordLegCommand(*msg, clock_.Now());
    const ros::Time& stamp = msg->header.stamp;
    if (stamp >= awaited_tick_ && stamp < awaited_tick_ + ros::Duration(options_.control_period_s)) {
      tick_answered_ = true;
    } else if (options_.lockstep && stamp >= awaited_tick_ + ros::Duration(options_.control_period_s) &&
               !warned_stamp_) {
      warned_stamp_ = true;
      ROS_WARN(
          "terrain_sim: lockstep: a leg command stamped %.6f s answers no state (the awaited one is %.6f s); "
          "copy the HopperState's header.stamp into the LegCommand",
          stamp.toSec(), awaited_tick_.toSec());
    }
  } catch (const core::InvalidArgument& e) {
    ROS_ERROR("terrain_sim: refused leg command: %s (holding %.1f N)", e.what(), held_command_N_);
  }
}

void HopperSim::AwaitCommand(const ros::Time& tick) {
  awaited_tick_ = tick;
  tick_answered_ = false;
  if (gave_up_ || leg_sub_.getNumPublishers() == 0) {
    // Nobody could answer: waiting would only stall the hop for a timeout per control period.
    if (!gave_up_ && missed_ticks_++ == 0) {
      ROS_WARN("terrain_sim: lockstep: nobody publishes on %s; running on with the last command (%.1f N)",
               topics_->LegCommandTopic().c_str(), held_command_N_);
    }
    ros::spinOnce();
    return;
  }
  const ros::WallTime start = ros::WallTime::now();
  const ros::WallTime deadline = start + ros::WallDuration(options_.command_timeout_s);
  bool asked = false;
  while (!tick_answered_) {
    if (core::StopRequested() || !ros::ok()) return;
    if (!asked &&
        (ros::WallTime::now() - start).toSec() >= std::min(kLivenessCheckS, 0.5 * options_.command_timeout_s)) {
      asked = true;
      if (!AnyPublisherAlive(leg_sub_.getTopic())) {
        // Killed: its link lingers. Remembered across hops until it (or another controller) publishes again.
        gave_up_ = controller_gone_ = true;
        gone_publishers_ = leg_sub_.getNumPublishers();
        ROS_WARN(
            "terrain_sim: lockstep: the controller's connection on %s is gone (its node no longer answers); running "
            "on with the last command (%.1f N) until a controller publishes again",
            topics_->LegCommandTopic().c_str(), held_command_N_);
        return;
      }
    }
    if (leg_sub_.getNumPublishers() == 0) {
      // The controller went away while we waited: nobody will answer, now or later in this hop.
      gave_up_ = true;
      ROS_WARN(
          "terrain_sim: lockstep: the controller's connection on %s is gone; running on with the last command "
          "(%.1f N)",
          topics_->LegCommandTopic().c_str(), held_command_N_);
      return;
    }
    if (ros::WallTime::now() >= deadline) {
      if (missed_ticks_++ == 0) {
        ROS_WARN(
            "terrain_sim: lockstep: no leg command on %s stamped %.6f s (the state at t = %.4f s) within "
            "%.3g s; holding the last command (%.1f N) and going on",
            topics_->LegCommandTopic().c_str(), tick.toSec(), tick.toSec(), options_.command_timeout_s,
            held_command_N_);
      }
      if (++consecutive_misses_ >= kMaxConsecutiveMisses) {
        gave_up_ = true;
        ROS_WARN(
            "terrain_sim: lockstep: the controller missed %d control periods in a row; running free with the "
            "last command for the rest of this hop",
            kMaxConsecutiveMisses);
      }
      return;
    }
    ros::getGlobalCallbackQueue()->callAvailable(ros::WallDuration(0.001));
  }
  consecutive_misses_ = 0;
}

void HopperSim::AwaitController() {
  // The controller's connections may still be forming when its kick-off arrives: give them up to one timeout, so
  // that the first control period is not lost to the race.
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(options_.command_timeout_s);
  while ((topics_->StateSubscribers() == 0 || leg_sub_.getNumPublishers() == 0) && ros::WallTime::now() < deadline &&
         !core::StopRequested() && ros::ok()) {
    ros::getGlobalCallbackQueue()->callAvailable(ros::WallDuration(0.001));
  }
}

TrialEnd HopperSim::Run(const granular_hopper::KickoffProfile& msg, std::uint32_t index,
                        const std::function<void()>& started) {
  // Checked when it was accepted.
  const RobotKickoff kick = RobotKickoffFromMsg(msg, ConfiguredDrive(options_.scenario));
  const robot::LegDrive drive = kick.drive;
  const double default_psi = options_.scenario.kick_angle_rad - M_PI / 2;
  std::optional<robot::Hop> hop;
  try {
    hop.emplace(*robot_, kick.angle_rad, drive, kick.profile, options_.scenario.hop);
  } catch (const core::InvalidArgument& e) {
    ROS_ERROR("terrain_sim: refused kick-off command: %s", e.what());
    robot_->Stand(default_psi);  // the refused stand may have moved it
    return {TrialEnd::Kind::kRefused, e.what()};
  }
  const std::int64_t start_ns = clock_.now_ns();
  started();
  held_command_N_ = 0.0;
  hop_start_ = clock_.Now();  // commands stamped before this hop are stale
  awaited_tick_ = hop_start_;
  missed_ticks_ = 0;
  consecutive_misses_ = 0;
  // A controller found dead stays so until it publishes again or another one connects.
  gave_up_ = controller_gone_ && leg_sub_.getNumPublishers() <= gone_publishers_;
  if (options_.lockstep && gave_up_) {
    ROS_WARN("terrain_sim: lockstep: the controller found gone earlier has not published again; hop %u runs on %.1f N",
             index, held_command_N_);
  }
  if (options_.lockstep && !gave_up_) AwaitController();
  const double dt = robot_->dt_s();
  const std::int64_t control_every = std::max<std::int64_t>(1, std::llround(options_.control_period_s / dt));
  const std::int64_t publish_every =
      std::max<std::int64_t>(1, std::llround(1.0 / (options_.scenario.publish_rate_hz * dt)));
  // Grains at their own rate, on a publishing step (0: none).
  const std::int64_t grains_every =
      robot_->bed() && options_.particles_rate_hz > 0.0
          ? publish_every *
                std::max<std::int64_t>(1, std::llround(1.0 / (options_.particles_rate_hz * dt * publish_every)))
          : 0;
  const double release_x = hop->ReleaseSoleX();
  ROS_INFO("terrain_sim: hop %u: %s", index, DescribeKickoff(msg, drive).c_str());
  auto stamp_at = [&](double t_s) -> std::int64_t { return start_ns + std::llround(t_s * 1e9); };

  clock_.StartPacing();
  std::int64_t n = 0, ticks = 0;
  try {
    while (!hop->Done() && !core::StopRequested() && ros::ok()) {
      const bool control = n % control_every == 0, publish = n % publish_every == 0;
      if (control || publish) {
        // Stamps from the step count, rounded once, as for the plate.
        const std::int64_t ns = start_ns + std::llround(static_cast<double>(n) * dt * 1e9);
        clock_.PaceTo(ns);
        clock_.Set(ns);
        const robot::HopSample s = hop->Sample();
        if (publish) topics_->PublishSample(clock_.Now(), s, hop->result(), release_x, index, false);
        if (publish && grains_every > 0 && n % grains_every == 0) {
          const robot::FootBed& bed = *robot_->bed();
          topics_->PublishGrains(clock_.Now(), bed.Grains(), robot_->Foot(), bed.AddedMass());
        }
        if (control) {
          topics_->PublishState(clock_.Now(), s, index);
          ++ticks;
          if (options_.lockstep) {
            AwaitCommand(clock_.Now());
          } else {
            ros::spinOnce();
          }
          if (replay_legs_) ApplyRecordedLegCommands();
          robot_->SetLegCommand(held_command_N_);
        }
      }
      hop->Step();
      ++n;
    }
  } catch (const core::SimulationError& e) {
    ROS_ERROR("terrain_sim: hop %u stopped: %s", index, e.what());
    robot_->Stand(default_psi);
    return {TrialEnd::Kind::kFailed, e.what()};
  }
  if (!hop->Done()) {
    ROS_WARN("terrain_sim: hop %u interrupted at t = %.4f s", index, robot_->state().t_s);
    return {TrialEnd::Kind::kInterrupted, "interrupted at t = " + core::FormatShort(robot_->state().t_s) + " s"};
  }
  // The ballistic flight in closed form, published at the publish rate so that rviz and bags show it.
  robot::HopSample last = hop->Sample();
  if (hop->HasFlight()) {
    const double period = 1.0 / options_.scenario.publish_rate_hz;
    for (double t = hop->FlightStart() + period; t < hop->Touchdown() && !core::StopRequested() && ros::ok();
         t += period) {
      clock_.PaceTo(stamp_at(t));
      clock_.Set(stamp_at(t));
      const robot::HopSample s = hop->FlightSample(t);
      topics_->PublishSample(clock_.Now(), s, hop->result(), release_x, index, false);
      topics_->PublishState(clock_.Now(), s, index);
      // The flight is closed-form and waits for nobody, but a controller that answers these states answers them.
      awaited_tick_ = clock_.Now();
      ros::spinOnce();
    }
    last = hop->FlightSample(hop->Touchdown());
  }
  clock_.Set(std::max(clock_.now_ns(), stamp_at(last.t_s)));
  topics_->PublishSample(clock_.Now(), last, hop->result(), release_x, index, true);
  topics_->PublishState(clock_.Now(), last, index);
  LogSummary(hop->result(), hop->phase(), index);
  if (options_.lockstep && missed_ticks_ > 0) {
    ROS_WARN(
        "terrain_sim: lockstep: %u of %lld control periods of hop %u had no leg command in time; the last "
        "command was held for them",
        missed_ticks_, static_cast<long long>(ticks), index);
  }
  const std::string summary = HopSummary(hop->result(), hop->phase());
  robot_->Stand(default_psi);
  return {TrialEnd::Kind::kFinished, summary};
}

void HopperSim::LogSummary(const robot::HopResult& r, robot::RobotPhase end, std::uint32_t index) const {
  ROS_INFO("hop summary, hop %u (%s):", index, robot::RobotPhaseName(end));
  if (!r.took_off) {
    ROS_INFO("  no take-off within %.3f s: efficiency 0, sinkage %.2f mm", options_.scenario.hop.max_stance_s,
             r.sinkage_m * 1e3);
    return;
  }
  ROS_INFO("  hopping efficiency       %8.3f (kinetic energy at take-off / energy used)", r.efficiency);
  ROS_INFO("  energy used              %8.3f J", r.energy_used_J);
  ROS_INFO("  take-off                 %8.3f m/s at %.1f deg, t = %.4f s", r.takeoff_velocity_mps.norm(),
           core::RadToDeg(r.takeoff_angle_rad), r.takeoff_time_s);
  ROS_INFO("  foot slip                %8.2f mm", r.slip_m * 1e3);
  ROS_INFO("  sinkage                  %8.2f mm", r.sinkage_m * 1e3);
  ROS_INFO("  peak foot force          %8.1f N", r.peak_foot_force_N);
  ROS_INFO("  jump height / distance   %8.3f m / %.3f m (ballistic)", r.jump_height_m, r.jump_distance_m);
  ROS_INFO("  take-off pitch rate      %8.2f rad/s", r.takeoff_pitch_rate_radps);
  if (end != robot::RobotPhase::kLanded) return;
  if (r.lands_upright) {
    ROS_INFO("  lands on its foot        %8.3f m ahead, pitched %.0f deg", r.landing_x_m,
             core::RadToDeg(r.touchdown_pitch_rad));
  } else {
    ROS_WARN(
        "  lands NOT on its foot: pitched %.0f deg when the sole reaches the surface (more than %.0f deg from "
        "level), so its body meets the ground first",
        core::RadToDeg(r.touchdown_pitch_rad), core::RadToDeg(robot::kUprightPitchRad));
  }
}

}  // namespace granular_hopper_ros
