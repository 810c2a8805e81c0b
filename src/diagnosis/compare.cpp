#include "granular_hopper/diagnosis/compare.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/robot/hop.h"
#include "granular_hopper/robot/hopper_frames.h"

namespace granular_hopper::diagnosis {

using core::FormatShort;
using core::InvalidArgument;

namespace {

std::size_t PeakIndex(const AlignedTrial& trial) {
  std::size_t peak = 0;
  for (std::size_t i = 1; i < trial.command_N.size(); ++i) {
    if (trial.command_N[i].norm() > trial.command_N[peak].norm()) peak = i;
  }
  return peak;
}

// The drive axis: the command's direction at its peak (Resimulate checks that the rest of the command keeps it).
Eigen::Vector3d DriveAxis(const AlignedTrial& trial) {
  const Eigen::Vector3d axis = trial.command_N[PeakIndex(trial)].normalized();
  if (!(axis.z() < 0.0 && axis.x() >= -1e-9)) {
    throw InvalidArgument("'" + trial.source + "': the drive force at its peak points (" + FormatShort(axis.x()) +
                          ", " + FormatShort(axis.y()) + ", " + FormatShort(axis.z()) +
                          "); the model's drive pushes down and forward (x >= 0, z < 0)");
  }
  return axis;
}

}  // namespace

PlateScenario StableStep(const PlateScenario& scenario) {
  if (scenario.backend != "rom") return scenario;
  const double critical =
      rom::RomTerrain(MakeRomTerrainLaws(scenario.terrain)).CriticalTimeStep(scenario.plate.mass_kg);
  PlateScenario sc = scenario;
  // 0.45 rather than the backend's limit of 0.5, so that rounding never puts the step just above it.
  if (std::isfinite(critical) && sc.simulation.dt_s > 0.5 * critical) sc.simulation.dt_s = 0.45 * critical;
  return sc;
}

double DriveAngle(const AlignedTrial& trial) {
  const Eigen::Vector3d axis = DriveAxis(trial);
  return std::atan2(-axis.z(), axis.x());
}

Resimulation Resimulate(const AlignedTrial& trial, const PlateScenario& scenario) {
  const std::size_t peak = PeakIndex(trial);
  const Eigen::Vector3d axis = DriveAxis(trial);
  std::vector<double> forces(trial.t_s.size());
  for (std::size_t i = 0; i < forces.size(); ++i) {
    const Eigen::Vector3d& f = trial.command_N[i];
    const double along = f.dot(axis);
    if (f.norm() > 1e-3 * trial.command_N[peak].norm() &&
        (f - along * axis).norm() > std::sin(M_PI / 180.0) * f.norm()) {
      throw InvalidArgument("'" + trial.source + "': the drive force at t = " + FormatShort(trial.t_s[i]) +
                            " s is more than 1 deg off its direction at the peak; the model drives along one axis");
    }
    forces[i] = std::max(0.0, along);
  }
  Resimulation out;
  out.angle_rad = std::atan2(-axis.z(), axis.x());
  // The drive ends with the recorded force (one zero sample after its last non-zero one); the rest of the recording
  // is the model's post-drive window, so that its phases (rebound, rest) follow the drive as in a live trial.
  std::size_t last = 0;
  for (std::size_t i = 0; i < forces.size(); ++i) {
    if (forces[i] > 0.0) last = i;
  }
  const std::size_t n_drive = std::min(forces.size(), last + 2);
  const std::vector<double> drive_t(trial.t_s.begin(), trial.t_s.begin() + n_drive);
  const std::vector<double> drive_f(forces.begin(), forces.begin() + n_drive);
  auto backend = MakePlateBackend(StableStep(scenario));
  core::PlateTrial sim(*backend, core::KickoffProfile::Sampled(drive_t, drive_f, out.angle_rad),
                       std::max(0.0, trial.t_s.back() - drive_t.back()));
  const double dt = sim.TimeStep();
  for (double t : trial.t_s) {
    // The state at the step nearest the grid time (the grid is far coarser than the model's step).
    const auto target = static_cast<std::int64_t>(std::llround(t / dt));
    while (sim.StepIndex() < target && !sim.Done()) sim.Step();
    const core::PlateState& s = sim.State();
    out.position_m.push_back(s.p_WPo_m);
    out.terrain_N.push_back(s.F_Po_W_N);
    out.phase.push_back(PhaseOf(sim.Metrics().phase));
  }
  out.channels = Channels(out.position_m, trial.terrain_N ? &out.terrain_N : nullptr);
  return out;
}

namespace {

robot::LegDrive DriveOf(const HopKickoff& kick, const RobotScenario& sc) {
  switch (kick.drive) {
    case HopKickoff::Drive::kSpring:
      return robot::LegDrive::kSpring;
    case HopKickoff::Drive::kForceProfile:
      return robot::LegDrive::kForceProfile;
    case HopKickoff::Drive::kConfigured:
      break;
  }
  return sc.drive == "profile" ? robot::LegDrive::kForceProfile : robot::LegDrive::kSpring;
}

Resimulation ResimulateHop(const TrialData& trial, const RobotScenario& sc, robot::HopperParams params) {
  const AlignedHop& h = *trial.aligned.hop;
  // A fit may try a foot contact stiffer than the config's step resolves; the step is numerics, not the model.
  robot::HopperDynamics robot(robot::HopperDynamics::WithStableStep(std::move(params)));
  const robot::LegDrive drive = DriveOf(h.kickoff, sc);
  if (drive == robot::LegDrive::kForceProfile && !h.kickoff.profile) {
    throw InvalidArgument("'" + trial.source() +
                          "': the kick-off drives the leg by a force profile but carries none (times/forces or "
                          "f_max/t_end)");
  }
  robot::Hop hop(robot, h.kickoff.angle_rad, drive,
                 drive == robot::LegDrive::kForceProfile ? h.kickoff.profile : std::nullopt, sc.hop);
  const double dt = robot.dt_s();
  const double g = robot.params().gravity_mps2;
  std::size_t next_command = 0;
  // The model's hop on the recording's grid, with the streams the recording has.
  AlignedHop m;
  m.body_recorded = h.body_recorded;
  if (h.foot) m.foot.emplace();
  if (h.foot_wrench) m.foot_wrench.emplace();
  if (h.imu) m.imu.emplace();
  if (h.leg_joint) m.leg_joint.emplace();
  const robot::HopperModel& urdf = robot.params().model;
  Resimulation out;  // position_m: the sole centre, for the discovery's foot states
  std::optional<robot::HopSample> before;
  for (double t : trial.aligned.t_s) {
    // The state at the step nearest the grid time; commands act from their own time on (zero-order hold).
    while (!hop.Done() && robot.state().t_s + 0.5 * dt < t) {
      while (next_command < h.command_t_s.size() && h.command_t_s[next_command] <= robot.state().t_s + 0.5 * dt)
        robot.SetLegCommand(h.command_N[next_command++]);
      hop.Step();
    }
    const robot::HopSample s = hop.Done() && hop.HasFlight() ? hop.FlightSample(t) : hop.Sample();
    m.body.emplace_back(s.k.body.p_m.x(), s.k.body.p_m.y(), s.k.body.angle_rad);
    if (m.foot) m.foot->emplace_back(s.k.p_W_sole_centre.x(), s.k.p_W_sole_centre.y(), s.k.sole_angle_rad);
    if (m.foot_wrench) m.foot_wrench->push_back(robot::FootWrenchOf(s));
    if (m.imu) m.imu->push_back(robot::ImuBetween(before ? *before : s, s, g).AsVector());
    if (m.leg_joint) {
      // As /joint_states carries it (wrapped to (-pi, pi]), unwrapped as the recording is.
      double q = robot::JointPositions(urdf, s.k)[0];
      if (!m.leg_joint->empty()) q += 2.0 * M_PI * std::round((m.leg_joint->back() - q) / (2.0 * M_PI));
      m.leg_joint->push_back(q);
    }
    out.position_m.emplace_back(s.k.p_W_sole_centre.x(), 0.0, s.k.p_W_sole_centre.y());
    before = s;
  }
  out.angle_rad = h.kickoff.angle_rad;
  // The model's own release position: it stands where the recording stood.
  m.body_x0_m = m.body.front().x();
  m.foot_x0_m = out.position_m.front().x();
  out.channels = HopChannels(m);
  out.phase = HopPhases(trial.aligned.t_s, m.body);
  return out;
}

}  // namespace

Resimulation Resimulate(const TrialData& trial, const Model& model) {
  if (trial.is_hop() != model.IsRobot()) {
    throw InvalidArgument("'" + trial.source() + "' is a " + (trial.is_hop() ? "hop" : "plate trial") +
                          " but the model is a " + model.kind() + " scenario: a " +
                          (trial.is_hop() ? "robot config (with a robot section)" : "plate config") + " is needed");
  }
  if (model.backend() != "rom") {
    throw InvalidArgument(std::string("the ") + model.kind() + " model has backend: " + model.backend() +
                          "; the diagnosis re-simulates the reduced-order model, expected backend: rom");
  }
  if (!trial.is_hop()) return Resimulate(trial.aligned, model.plate());
  return ResimulateHop(trial, model.robot(), model.robot_params());
}

std::vector<Residual> ResidualsByPhase(const TrialData& trial, const Resimulation& sim,
                                       const std::vector<ChannelSpec>& table) {
  const auto& real = trial.channels;
  const auto& model = sim.channels;
  std::vector<Residual> out;
  std::vector<double> e(trial.samples());
  for (std::size_t ch = 0; ch < real.size(); ++ch) {
    const std::vector<double>& c_real = real[ch];
    const double range = RecordedRange(trial, ch);
    RawResidual(trial, ch, model[ch], e.data());
    std::map<Phase, Residual> by_phase;
    for (std::size_t i = 0; i < c_real.size(); ++i) {
      if (!trial.present[ch][i]) continue;
      Residual& r = by_phase[sim.phase[i]];
      if (r.samples == 0) {
        r.channel = table[trial.ids[ch]].name;
        r.phase = sim.phase[i];
        r.t_start_s = trial.aligned.t_s[i];
      }
      ++r.samples;
      r.t_end_s = trial.aligned.t_s[i];
      r.rms += e[i] * e[i];
    }
    for (auto& [phase, r] : by_phase) {
      r.rms = std::sqrt(r.rms / static_cast<double>(r.samples));
      r.nrmse = range > 0.0 ? r.rms / range : 0.0;
      out.push_back(r);
    }
  }
  return out;
}

}  // namespace granular_hopper::diagnosis
