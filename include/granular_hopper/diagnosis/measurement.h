// Measurement, not physics: a mismatch a faulty recording makes rather than a missing law. Two such faults are
// modelled: a constant delay of the pose stream against the command (a motion-capture latency, clocks that differ),
// and a gain error of one recorded channel (a miscalibrated sensor). Each maps what the model says onto what the
// faulty recording reads (the recordings and their noise are left as they are), is fitted with the model's
// parameters, and is compared by BIC with the physics terms.
#pragma once

#include <string>
#include <vector>

#include "granular_hopper/diagnosis/candidates.h"
#include "granular_hopper/diagnosis/dataset.h"

namespace granular_hopper::diagnosis {

/// The largest pose delay tried, either way [s].
constexpr double kMaxPoseDelayS = 0.025;

/// The pose channels (depth and slip; a hop's body and foot poses) read delay_s late: what the model says at
/// t - delay_s.
MeasurementModel PoseDelayModel(double start_s);
/// The channel of row `channel` of ChannelTable(robot) reads `gain` times the truth.
MeasurementModel ChannelGainModel(bool robot, std::size_t channel, double start_gain);

struct MeasurementFit {
  std::string kind;                   // pose_delay or channel_scale
  std::string channel;                // channel_scale: which
  double estimate = 0.0;              // the delay [s] or the gain [-]
  Recalibration fit;                  // the model's parameters refitted with the fault
  MeasurementModel model;             // the fault, to see a model's simulation through it
  double bic = 0.0, delta_bic = 0.0;  // against the recalibrated model
};

/// Both faults fitted on top of `model` (the model recalibrated to these recordings; `given`, the model as given, is a
/// second start for the delay) with `names` re-fitted; best (lowest delta BIC) first.
std::vector<MeasurementFit> SearchMeasurement(const Dataset& data, const Model& model, const Model& given,
                                              const std::vector<std::string>& names, int* simulations = nullptr);

}  // namespace granular_hopper::diagnosis
