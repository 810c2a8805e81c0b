// Running figures of one hop: depth, speed, slip, effective friction, phase.
#pragma once

#include <cstdint>
#include <limits>

#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/core/plate_state.h"

namespace granular_hopper::core {

enum class HopPhase : std::uint8_t { kIdle = 0, kLoading = 1, kUnloading = 2, kRebound = 3, kRest = 4 };
const char* PhaseName(HopPhase phase);

/// Loading while the drive force rises, unloading while it falls, then rebound (moving back out of the bed
/// faster than kReboundSpeedMps) or rest.
HopPhase ClassifyPlatePhase(const KickoffProfile& profile, double t_s, double v_axis_mps);
constexpr double kReboundSpeedMps = 1e-4;

struct HopMetrics {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  HopPhase phase = HopPhase::kIdle;
  double time_s = 0.0;
  double depth_m = 0.0;        // vertical, below the initial surface
  double axis_travel_m = 0.0;  // along the drive axis
  double slip_m = 0.0;         // horizontal, along the surface
  double intrusion_speed_mps = 0.0;
  double peak_intrusion_speed_mps = 0.0;
  double peak_speed_time_s = 0.0;
  double mu_eff = kNaN;       // current, eq. 3
  double mean_mu_eff = kNaN;  // load-weighted over the drive: sum(F_f dt) / sum(N dt)
  double added_mass_kg = kNaN;
};

/// Accumulates HopMetrics from the states of one trial, one Update per physics step.
class HopMetricsTracker {
 public:
  explicit HopMetricsTracker(KickoffProfile profile);
  void Update(const PlateState& state);
  const HopMetrics& Current() const { return metrics_; }
  /// What Update has accumulated, for checkpoints: Restore(state()) continues the trial bit-identically.
  struct State {
    HopMetrics metrics;
    double sum_friction = 0.0, sum_normal = 0.0;
  };
  State state() const { return {metrics_, sum_friction_, sum_normal_}; }
  void Restore(const State& s) {
    metrics_ = s.metrics;
    sum_friction_ = s.sum_friction;
    sum_normal_ = s.sum_normal;
  }

 private:
  KickoffProfile profile_;
  HopMetrics metrics_;
  double sum_friction_ = 0.0;
  double sum_normal_ = 0.0;
};

}  // namespace granular_hopper::core
