// Reads a recorded plate trial from a bag in the diagnosis schema (docs/recordings.md, "The recording schema"): /plate/command and
// /plate/pose required, /plate/terrain_wrench and /granular_hopper/config optional; times from header stamps.
#pragma once

#include <string>
#include <vector>

#include "granular_hopper/diagnosis/recording.h"

namespace granular_hopper_ros {

/// Throws std::runtime_error for a bag that cannot be read, and core::InvalidArgument naming bag and topic for a
/// required topic that is missing or holds another message type.
granular_hopper::diagnosis::PlateRecording ReadPlateRecording(const std::string& bag_path);

/// Writes a recording in the same schema (record time = header stamp; the pose's orientation is the identity), in
/// `frame_id`. Throws std::runtime_error if the bag cannot be written and core::InvalidArgument for a stamp that a
/// bag cannot hold (negative or not finite); the bag appears under its name only once complete.
void WritePlateRecording(const std::string& bag_path, const granular_hopper::diagnosis::PlateRecording& recording,
                         const std::string& frame_id = "world");

/// Whether the bag holds a robot recording (any /hopper/ topic) rather than a plate trial. Throws std::runtime_error
/// for a bag that cannot be read.
bool IsHopRecording(const std::string& bag_path);

/// Reads a robot recording (docs/recordings.md): /kickoff (each hop's release at its record time) and at least one of
/// /hopper/body_pose and /hopper/imu (sensor_msgs/Imu in base_link's axes) required; /hopper/foot_pose,
/// /hopper/foot_wrench, /joint_states (each named joint's position), /hopper/leg_command (at their record times) and
/// /granular_hopper/config optional. Poses become planar (x, z, pitch):
/// the pitch is the angle of the pose's x axis in the x-z plane, so a small roll or yaw of a real rig's pose does not
/// refuse it. Throws like ReadPlateRecording.
granular_hopper::diagnosis::HopRecording ReadHopRecording(const std::string& bag_path);

/// Writes a robot recording in the same schema (record time = header stamp, the release at the kick-off's time):
/// poses and the foot wrench in frame_id, the IMU in imu_frame_id.
void WriteHopRecording(const std::string& bag_path, const granular_hopper::diagnosis::HopRecording& recording,
                       const std::string& frame_id = "world", const std::string& imu_frame_id = "base_link");

/// What a set of recording bags holds, as hop_diagnose reads them: plate trials (one per bag, aligned on dt_s) or
/// robot sessions (aligned once the model names the leg's joint), and the first recorded config ("" if none).
struct RecordingBags {
  std::vector<granular_hopper::diagnosis::AlignedTrial> plate_trials;
  std::vector<granular_hopper::diagnosis::HopRecording> hops;
  std::string config_yaml;
};
/// Throws as the readers and Align do; a bag that holds neither kind is refused naming what it lacks.
RecordingBags ReadRecordingBags(const std::vector<std::string>& bag_paths, double dt_s);

}  // namespace granular_hopper_ros
