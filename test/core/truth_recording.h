// Test helper: a "real" plate recording of the paper's drive (500 N, 0.1 s) at an angle, written by a truth model
// through the core's generator (diagnosis::SimulateRecording), named after the angle.
#pragma once

#include <string>

#include "granular_hopper/diagnosis/concealed.h"

namespace granular_hopper::diagnosis::testing {

using diagnosis::RecordOptions;

inline PlateRecording RecordTrial(const PlateScenario& truth, double angle_deg, const RecordOptions& o = {}) {
  return diagnosis::SimulateRecording(truth, {angle_deg, 500.0, 0.1}, o,
                                      "truth_" + std::to_string(static_cast<int>(angle_deg)) + ".bag");
}

}  // namespace granular_hopper::diagnosis::testing
