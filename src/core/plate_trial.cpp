#include "granular_hopper/core/plate_trial.h"

#include <cmath>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::core {

PlateTrial::PlateTrial(PlateBackend& backend, KickoffProfile profile, double post_drive_s)
    : backend_(backend), profile_(std::move(profile)), tracker_(profile_) {
  RequireIn("post-drive duration", post_drive_s, Interval::NonNegative(), "s");
  const double dt = backend_.TimeStep();
  total_steps_ = static_cast<std::int64_t>(std::ceil((profile_.DriveEnd() + post_drive_s) / dt - 1e-9));
  backend_.Reset(profile_.angle_rad());
}

void PlateTrial::Step() {
  if (Done()) return;
  // t from the integer step count, not an accumulated sum, so every run sees the same times.
  const double t = static_cast<double>(step_) * backend_.TimeStep();
  backend_.Step(profile_.Force(t, &profile_hint_));
  ++step_;
  tracker_.Update(backend_.State());
}

void PlateTrial::StepUntil(std::int64_t target_step) {
  while (!Done() && step_ < target_step) Step();
}

}  // namespace granular_hopper::core
