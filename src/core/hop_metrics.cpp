#include "granular_hopper/core/hop_metrics.h"

#include <algorithm>

namespace granular_hopper::core {

const char* PhaseName(HopPhase phase) {
  switch (phase) {
    case HopPhase::kIdle:
      return "idle";
    case HopPhase::kLoading:
      return "loading";
    case HopPhase::kUnloading:
      return "unloading";
    case HopPhase::kRebound:
      return "rebound";
    case HopPhase::kRest:
      return "rest";
  }
  return "?";
}

HopPhase ClassifyPlatePhase(const KickoffProfile& profile, double t_s, double v_axis_mps) {
  if (t_s < profile.PeakTime()) return HopPhase::kLoading;
  if (t_s <= profile.DriveEnd()) return HopPhase::kUnloading;
  return v_axis_mps < -kReboundSpeedMps ? HopPhase::kRebound : HopPhase::kRest;
}

HopMetricsTracker::HopMetricsTracker(KickoffProfile profile) : profile_(std::move(profile)) {}

void HopMetricsTracker::Update(const PlateState& s) {
  HopMetrics& m = metrics_;
  m.time_s = s.t_s;
  m.phase = ClassifyPlatePhase(profile_, s.t_s, s.v_axis_mps);
  m.depth_m = s.depth_m();
  m.axis_travel_m = s.s_axis_m;
  m.slip_m = s.p_WPo_m.x();
  m.intrusion_speed_mps = s.v_axis_mps;
  if (s.v_axis_mps > m.peak_intrusion_speed_mps) {
    m.peak_intrusion_speed_mps = s.v_axis_mps;
    m.peak_speed_time_s = s.t_s;
  }
  m.mu_eff = EffectiveFriction(s.f_friction_N, s.n_bottom_N);
  // Equal steps, so the load-weighted mean needs no dt.
  if (s.t_s <= profile_.DriveEnd()) {
    sum_friction_ += s.f_friction_N;
    sum_normal_ += s.n_bottom_N;
  }
  m.mean_mu_eff = EffectiveFriction(sum_friction_, sum_normal_);
  m.added_mass_kg = s.added_mass_kg;
}

}  // namespace granular_hopper::core
