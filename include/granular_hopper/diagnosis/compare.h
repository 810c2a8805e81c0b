// Re-simulate a recorded trial with its recorded command through a model, and
// locate where the two differ: residual per channel and phase.
#pragma once

#include <string>
#include <vector>

#include "granular_hopper/core/hop_metrics.h"
#include "granular_hopper/diagnosis/dataset.h"
#include "granular_hopper/diagnosis/model.h"
#include "granular_hopper/diagnosis/recording.h"
#include "granular_hopper/plate_scenario.h"

namespace granular_hopper::diagnosis {

/// The model's answer to a recorded command, on the recording's grid.
struct Resimulation {
  double angle_rad = 0.0;  // drive axis, read from the recorded command's direction (a hop's kick-off angle)
  std::vector<Eigen::Vector3d> position_m, terrain_N;  // a plate's; for a hop position_m is the sole centre
  std::vector<std::vector<double>> channels;           // the trial's channels (its ids) as the model has them
  std::vector<Phase> phase;  // of the model's trial: loading, unloading, rebound, rest; a hop's, as its recording's
};

/// The drive's angle below the horizontal [rad], from the recorded command's direction at its peak; throws
/// InvalidArgument naming the recording if it points up or backwards.
double DriveAngle(const AlignedTrial& trial);

/// The scenario with its ROM step shortened to one its laws are stable with, if its own step is not: a fit may
/// try laws stiffer than the config's step resolves, and the step is numerics, not the model being fitted.
PlateScenario StableStep(const PlateScenario& scenario);

/// Runs the scenario's plate backend (at StableStep) under the recorded drive force (its magnitude as a sampled profile
/// along the direction it had at its peak) for as long as the recording lasts. Throws InvalidArgument naming the
/// recording if the command does not keep one direction (more than 1 degree off), or points up or backwards.
Resimulation Resimulate(const AlignedTrial& trial, const PlateScenario& scenario);

/// Either kind: a plate trial as above, or a hop through the robot ROM (at a step its contact is stable with) under
/// its recorded kick-off (the spring released at the kick-off angle, or the force profile) and its recorded leg
/// commands (zero-order hold from their times), the ballistic flight in closed form and held at touch-down. Throws
/// InvalidArgument for a model of the other kind, or one that is not a ROM.
Resimulation Resimulate(const TrialData& trial, const Model& model);

/// Residual of one channel in one phase: root mean square of (recorded - simulated), and that divided by the
/// channel's recorded range over the whole trial (NRMSE). t_start/t_end: first and last sample of the phase.
struct Residual {
  std::string channel;  // depth (-z of the pose), slip (x of the pose), terrain_normal (z), terrain_tangential (x)
  Phase phase = Phase::kLoading;
  std::size_t samples = 0;
  double rms = 0.0, nrmse = 0.0;
  double t_start_s = 0.0, t_end_s = 0.0;
};

/// Every channel the recording has, per phase with samples, in channel then phase order.
std::vector<Residual> ResidualsByPhase(const TrialData& trial, const Resimulation& sim,
                                       const std::vector<ChannelSpec>& table);

}  // namespace granular_hopper::diagnosis
