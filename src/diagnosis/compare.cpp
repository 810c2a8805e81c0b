#include "granular_hopper/diagnosis/compare.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/plate_trial.h"

namespace granular_hopper::diagnosis {

using core::FormatShort;
using core::InvalidArgument;

Resimulation Resimulate(const AlignedTrial& trial, const PlateScenario& scenario) {
  // The drive axis: the command's direction at its peak; the rest of the command must keep it.
  std::size_t peak = 0;
  for (std::size_t i = 1; i < trial.command_N.size(); ++i) {
    if (trial.command_N[i].norm() > trial.command_N[peak].norm()) peak = i;
  }
  const Eigen::Vector3d axis = trial.command_N[peak].normalized();
  if (!(axis.z() < 0.0 && axis.x() >= -1e-9)) {
    throw InvalidArgument("'" + trial.source + "': the drive force at its peak points (" + FormatShort(axis.x()) +
                          ", " + FormatShort(axis.y()) + ", " + FormatShort(axis.z()) +
                          "); the model's drive pushes down and forward (x >= 0, z < 0)");
  }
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
  auto backend = MakePlateBackend(scenario);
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
    out.phase.push_back(sim.Metrics().phase);
  }
  return out;
}

std::vector<Residual> ResidualsByPhase(const AlignedTrial& trial, const Resimulation& sim) {
  struct Channel {
    std::string name;
    std::vector<double> real, model;
  };
  std::vector<Channel> channels(2);
  channels[0].name = "depth";
  channels[1].name = "slip";
  for (std::size_t i = 0; i < trial.t_s.size(); ++i) {
    channels[0].real.push_back(-trial.position_m[i].z());
    channels[0].model.push_back(-sim.position_m[i].z());
    channels[1].real.push_back(trial.position_m[i].x());
    channels[1].model.push_back(sim.position_m[i].x());
  }
  if (trial.terrain_N) {
    Channel n{"terrain_normal", {}, {}}, t{"terrain_tangential", {}, {}};
    for (std::size_t i = 0; i < trial.t_s.size(); ++i) {
      n.real.push_back((*trial.terrain_N)[i].z());
      n.model.push_back(sim.terrain_N[i].z());
      t.real.push_back((*trial.terrain_N)[i].x());
      t.model.push_back(sim.terrain_N[i].x());
    }
    channels.push_back(n);
    channels.push_back(t);
  }
  std::vector<Residual> out;
  for (const Channel& c : channels) {
    const auto [lo, hi] = std::minmax_element(c.real.begin(), c.real.end());
    const double range = *hi - *lo;
    std::map<core::HopPhase, Residual> by_phase;
    for (std::size_t i = 0; i < c.real.size(); ++i) {
      Residual& r = by_phase[sim.phase[i]];
      if (r.samples == 0) {
        r.channel = c.name;
        r.phase = sim.phase[i];
        r.t_start_s = trial.t_s[i];
      }
      ++r.samples;
      r.t_end_s = trial.t_s[i];
      const double e = c.real[i] - c.model[i];
      r.rms += e * e;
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
