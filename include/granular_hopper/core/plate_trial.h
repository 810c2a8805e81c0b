// One plate kick-off from rest to the end of the observation window, on any PlateBackend.
//
// The node, the replay and the offline tools all run trials through this class, so the same profile and the
// same configuration give bit-identical states wherever they run.
#pragma once

#include <cstdint>

#include "granular_hopper/core/hop_metrics.h"
#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/core/plate_backend.h"

namespace granular_hopper::core {

/// The steps a trial of the profile's drive plus post_drive_s takes at dt_s; throws InvalidArgument naming both
/// durations, the step and simulation.max_steps if that is more than max_steps.
std::int64_t TrialSteps(const KickoffProfile& profile, double post_drive_s, double dt_s,
                        std::int64_t max_steps = kDefaultMaxTrialSteps);

class PlateTrial {
 public:
  /// Resets the backend for the profile's axis. The trial lasts the drive plus post_drive_s (>= 0) [s], at most
  /// max_steps steps (else InvalidArgument, before the backend is touched).
  PlateTrial(PlateBackend& backend, KickoffProfile profile, double post_drive_s,
             std::int64_t max_steps = kDefaultMaxTrialSteps);

  /// Where a trial stands, for checkpoints (trivially copyable).
  struct Progress {
    std::int64_t step = 0;
    std::size_t profile_hint = 0;
    HopMetricsTracker::State tracker;
  };
  /// Continues a trial from `from` on a backend already restored to that moment (it is not Reset): with the
  /// backend's own saved state the rest of the trial is bit-identical to one never interrupted.
  PlateTrial(PlateBackend& backend, KickoffProfile profile, double post_drive_s, std::int64_t max_steps,
             const Progress& from);
  Progress progress() const { return {step_, profile_hint_, tracker_.state()}; }

  bool Done() const { return step_ >= total_steps_; }
  /// One physics step with the drive force at the current time. Does nothing once Done().
  void Step();
  /// Steps until Done() or until the step index reaches target_step.
  void StepUntil(std::int64_t target_step);

  std::int64_t StepIndex() const { return step_; }
  std::int64_t TotalSteps() const { return total_steps_; }
  double TimeStep() const { return backend_.TimeStep(); }
  const PlateState& State() const { return backend_.State(); }
  const HopMetrics& Metrics() const { return tracker_.Current(); }
  const KickoffProfile& Profile() const { return profile_; }

 private:
  PlateBackend& backend_;
  KickoffProfile profile_;
  HopMetricsTracker tracker_;
  std::int64_t step_ = 0;
  std::int64_t total_steps_ = 0;
  std::size_t profile_hint_ = 0;  // the sampled drive's interval at the current step
};

}  // namespace granular_hopper::core
