// Test helper: a "real" plate recording written by a truth model (the schema the diagnosis reads), with a clock
// offset, zero samples before the drive, and optional Gaussian noise on the pose. Header-only, for the tests.
#pragma once

#include <cmath>
#include <random>
#include <string>

#include "granular_hopper/core/plate_trial.h"
#include "granular_hopper/diagnosis/recording.h"
#include "granular_hopper/plate_scenario.h"

namespace granular_hopper::diagnosis::testing {

struct RecordOptions {
  double offset_s = 0.0;       // the rig's clock at the drive's onset
  int pre_samples = 3;         // zero samples before the onset
  double period_s = 1e-3;      // recording period
  double post_drive_s = 0.05;  // recorded after the drive
  double pose_sigma_m = 0.0;   // Gaussian noise on x and z of the pose
  unsigned seed = 1;
  bool with_terrain = false;  // record /plate/terrain_wrench too
};

inline PlateRecording RecordTrial(const PlateScenario& truth, double angle_deg, const RecordOptions& o = {}) {
  auto backend = MakePlateBackend(truth);
  const auto profile = core::PaperProfile(core::DegToRad(angle_deg));
  core::PlateTrial trial(*backend, profile, o.post_drive_s);
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> noise(0.0, o.pose_sigma_m > 0.0 ? o.pose_sigma_m : 1.0);
  auto jitter = [&] { return o.pose_sigma_m > 0.0 ? noise(rng) : 0.0; };
  PlateRecording r;
  r.source = "truth_" + std::to_string(static_cast<int>(angle_deg)) + ".bag";
  r.command_N.topic = "/plate/command";
  r.position_m.topic = "/plate/pose";
  if (o.with_terrain) r.terrain_N = Stream{"/plate/terrain_wrench", {}, {}};
  auto streams = [&] {
    std::vector<Stream*> s{&r.command_N, &r.position_m};
    if (r.terrain_N) s.push_back(&*r.terrain_N);
    return s;
  };
  for (int i = -o.pre_samples; i < 0; ++i) {
    for (Stream* s : streams()) {
      s->t_s.push_back(o.offset_s + i * o.period_s);
      s->v.push_back(Eigen::Vector3d::Zero());
    }
  }
  const auto every = static_cast<std::int64_t>(std::llround(o.period_s / trial.TimeStep()));
  while (true) {
    const core::PlateState& s = trial.State();
    for (Stream* st : streams()) st->t_s.push_back(o.offset_s + s.t_s);
    r.command_N.v.push_back(s.drive_force_N * profile.Axis_W());
    const double nx = jitter(), nz = jitter();  // in this order, for the same noise on every compiler
    r.position_m.v.push_back(s.p_WPo_m + Eigen::Vector3d(nx, 0.0, nz));
    if (r.terrain_N) r.terrain_N->v.push_back(s.F_Po_W_N);
    if (trial.Done()) break;
    trial.StepUntil(trial.StepIndex() + every);
  }
  return r;
}

}  // namespace granular_hopper::diagnosis::testing
