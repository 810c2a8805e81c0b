// A plate trial as a recording bag in the diagnosis schema (standard messages, so a real rig can write the
// same): /plate/command, /plate/pose, /plate/terrain_wrench (+ /plate/contact, /plate/twist, /kickoff and the
// model's config), stamped from start_time.
#pragma once

#include <string>
#include <vector>

#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/core/plate_state.h"

namespace granular_hopper_ros {

namespace core = granular_hopper::core;

struct TrialBagFrames {
  std::string world = "world";
  std::string plate = "plate";
};

/// Writes states (in time order, t_s from the trial start) to path; throws std::runtime_error if it cannot.
void WriteTrialBag(const std::string& path, const std::vector<core::PlateState>& states,
                   const core::KickoffProfile& profile, const std::string& config_yaml, double start_time_s,
                   const TrialBagFrames& frames = {});

}  // namespace granular_hopper_ros
