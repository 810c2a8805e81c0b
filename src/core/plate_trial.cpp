#include "granular_hopper/core/plate_trial.h"

#include <cmath>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::core {

std::int64_t TrialSteps(const KickoffProfile& profile, double post_drive_s, double dt_s, std::int64_t max_steps) {
  RequireIn("post-drive duration", post_drive_s, Interval::NonNegative(), "s");
  RequireIn("time step", dt_s, Interval::Positive(), "s");
  const double duration = profile.DriveEnd() + post_drive_s;
  const double steps = std::ceil(duration / dt_s - 1e-9);
  if (!(steps <= static_cast<double>(max_steps))) {
    throw InvalidArgument("a trial of " + FormatShort(profile.DriveEnd()) + " s of drive and " +
                          FormatShort(post_drive_s) + " s after it takes " + FormatCount(steps) + " steps of " +
                          FormatShort(dt_s) + " s, more than simulation.max_steps = " + std::to_string(max_steps) +
                          ": shorten the drive or raise simulation.max_steps");
  }
  return static_cast<std::int64_t>(steps);
}

PlateTrial::PlateTrial(PlateBackend& backend, KickoffProfile profile, double post_drive_s, std::int64_t max_steps)
    : backend_(backend),
      profile_(std::move(profile)),
      tracker_(profile_),
      total_steps_(TrialSteps(profile_, post_drive_s, backend.TimeStep(), max_steps)) {
  backend_.Reset(profile_.angle_rad());
}

PlateTrial::PlateTrial(PlateBackend& backend, KickoffProfile profile, double post_drive_s, std::int64_t max_steps,
                       const Progress& from)
    : backend_(backend),
      profile_(std::move(profile)),
      tracker_(profile_),
      step_(from.step),
      total_steps_(TrialSteps(profile_, post_drive_s, backend.TimeStep(), max_steps)),
      profile_hint_(from.profile_hint) {
  RequireIn("resumed trial step", static_cast<double>(from.step),
            Interval::Closed(0.0, static_cast<double>(total_steps_)), "");
  tracker_.Restore(from.tracker);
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
