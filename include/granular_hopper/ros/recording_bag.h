// Reads a recorded plate trial from a bag in the diagnosis schema (README, "Recordings"): /plate/command and
// /plate/pose required, /plate/terrain_wrench and /granular_hopper/config optional; times from header stamps.
#pragma once

#include <string>

#include "granular_hopper/diagnosis/recording.h"

namespace granular_hopper_ros {

/// Throws std::runtime_error for a bag that cannot be read, and core::InvalidArgument naming bag and topic for a
/// required topic that is missing or holds another message type.
granular_hopper::diagnosis::PlateRecording ReadPlateRecording(const std::string& bag_path);

}  // namespace granular_hopper_ros
