// Proof on concealed effects: "real" recordings written by a truth model that has one effect more than the
// model the diagnosis is given (or, for the null cases, none), with that effect concealed: no terrain-wrench topic,
// so friction shows only through motion; an effect whose sign varies across trials, so that one fixed parameter fits
// their mean; noise larger than the effect in the raw channel; another parameter miscalibrated at the same time.
// The ground truth goes to a sidecar file the diagnosis never reads.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "granular_hopper/diagnosis/model.h"
#include "granular_hopper/diagnosis/realism.h"
#include "granular_hopper/diagnosis/recording.h"
#include "granular_hopper/plate_scenario.h"

namespace granular_hopper::diagnosis {

/// A plate trial to record: the half-sine drive F(t) = f_max sin(pi t / t_end) at angle_deg. A hop: kicked off at
/// angle_deg by the robot's configured drive (the spring; a force profile is this half sine), with a leg command of
/// command_N held from command_start_s to command_end_s after the release (a rover controller's; negative pulls hip
/// and foot together and loads the spring again).
struct TrialDesign {
  double angle_deg = 90.0;
  double f_max_N = 500.0;
  double t_end_s = 0.1;
  double command_N = 0.0;
  double command_start_s = 0.0, command_end_s = 0.0;
  bool has_command() const { return command_N != 0.0 && command_end_s > command_start_s; }
};

/// How a recording is written (the schema of docs/recordings.md).
struct RecordOptions {
  double offset_s = 0.0;         // the rig's clock at the drive's onset
  int pre_samples = 3;           // zero samples before the onset
  double period_s = 1e-3;        // recording period
  double post_drive_s = 0.05;    // recorded after the drive
  double pose_sigma_m = 0.0;     // Gaussian noise on x and z of the pose
  double terrain_sigma_N = 0.0;  // Gaussian noise on x and z of the terrain wrench
  bool with_terrain = false;     // record /plate/terrain_wrench too
  unsigned seed = 1;
  // Recording faults (measurement, not physics): the pose stamped this much late (a multiple of period_s: the pose
  // recorded at t is the plate's at t - delay), and the recorded depth this many times the true one.
  double pose_delay_s = 0.0;
  double depth_gain = 1.0;
  // Hops: the body's pose (/hopper/body_pose, with_body), the sole centre's (/hopper/foot_pose) and the foot wrench
  // (/hopper/foot_wrench, with_terrain) when asked. The pitch of either pose gets this noise [rad].
  bool with_body = true;
  bool with_foot = true;
  double angle_sigma_rad = 0.0;
  double moment_sigma_Nm = 0.0;  // on the foot wrench's moment
  // An IMU at the body origin (/hopper/imu, robot::ImuBetween), and its noise.
  bool with_imu = false;
  double imu_accel_sigma_mps2 = 0.0;
  double imu_rate_sigma_radps = 0.0;
  // The leg's joint positions (/joint_states, every joint of the URDF tree), and their noise [rad].
  bool with_joints = false;
  double joint_sigma_rad = 0.0;
};

/// A scenario's trial (the "rig" of a concealed case, or a fitted model's prediction) as a recording, simulated at
/// StableStep. Noise is drawn in a fixed order (pose x, pose z, wrench x, wrench z per sample), so the same seed
/// gives the same recording everywhere. Throws what the scenario's backend throws.
PlateRecording SimulateRecording(const PlateScenario& scenario, const TrialDesign& design, const RecordOptions& options,
                                 const std::string& source);
/// A robot scenario's hop as a recording (docs/recordings.md): the standing robot for pre_samples, the kick-off at
/// offset_s, then every period_s the poses (and foot wrench) through stance and the ballistic flight up to
/// touch-down. Noise is drawn in a fixed order (body x, z, pitch, foot x, z, pitch, wrench x, z, moment per sample).
/// Throws what the robot's dynamics throw.
HopRecording SimulateHopRecording(const RobotScenario& scenario, const TrialDesign& design,
                                  const RecordOptions& options, const std::string& source);

struct ConcealedCase {
  std::string name;
  std::string group;                           // named, other_form, open_world, null, measurement, design
  std::string expected_verdict;                // missing_physics, parameters_only, consistent, confounded, measurement
  std::string hidden_term;                     // the term the model lacks ("" for the null cases)
  std::string expected_family;                 // missing_physics: the family the term found must be of
  std::string hidden_formula;                  // the truth's form of the effect, in words and symbols
  std::vector<std::string> confounded_terms;   // the terms a confounded design cannot tell apart
  std::map<std::string, double> truth_values;  // the truth's values of the hidden term and miscalibrated ones
  std::map<std::string, double> model_values;  // the model's values of those
  std::vector<std::string> concealment;        // how the effect is hidden, one line each
  std::string fault_kind;                      // measurement: pose_delay or channel_scale
  double fault_value = 0.0;                    // its size (s, or the gain)
  Model truth, model;
  Model without;  // the truth without the hidden effect (for its size)
  std::vector<TrialDesign> trials;
  RecordOptions record;
  // How the recordings are delivered (realism.h): none for the ideal recordings of the proof, layers for a rig's.
  std::vector<Realism> realism;
};

/// Every plate case of the generator's table, in order: the ROM's own laws hidden (viscous_damping, ...,
/// angle_dependent_friction), the null cases (parameters_only, consistent), confounded, the named effects in other
/// functional forms than the ROM's laws, effects the ROM has no law for (open world), recording faults, and
/// designs of one trial per angle.
std::vector<std::string> ConcealedCaseNames();
/// The robot cases (robot_...): hops of a truth robot with a terrain law, a robot-side effect or nothing more than
/// the model, body motion only in some.
std::vector<std::string> HopCaseNames();
/// The names of one group (named, other_form, open_world, null, measurement, design, confounded; robot_named,
/// robot_side, robot_confounded, robot_null, robot_measurement, robot_body_only, robot_imu_only, robot_design).
std::vector<std::string> ConcealedCaseNames(const std::string& group);
bool IsHopCase(const std::string& name);
/// The named case built on `base` (a ROM scenario of the case's kind: config/plate_rom.yaml, or
/// config/robot_rom.yaml for a robot case). Throws InvalidArgument naming the known cases for an unknown name, or
/// the kind expected.
ConcealedCase MakeConcealedCase(const std::string& name, const Model& base);
/// Its recordings, one per trial design; trial k is seeded with record.seed + k and offset by a different clock. With
/// realism layers, each recording's motion-capture stream is delivered through them (ApplyRealism, from the noise-free
/// recording and the noisy one), and a plate's logger records at least 0.1 s of the plate at rest before the drive.
std::vector<PlateRecording> RecordCase(const ConcealedCase& c);
/// The same for a robot case: one recording (one hop) per design.
std::vector<HopRecording> RecordHopCase(const ConcealedCase& c);

/// Size of the hidden effect in each recorded channel: RMS over the trials of (truth - truth without the effect),
/// depth and slip [m] (a hop: body x and z [m], pitch [rad]); zero for the null cases.
std::map<std::string, double> EffectSize(const ConcealedCase& c);

/// The sidecar: the case, its truth and its concealment, as YAML.
std::string TruthSidecarYaml(const ConcealedCase& c);

/// Writes dir/model.yaml (the model the diagnosis is given) and dir/truth.yaml (the sidecar), creating dir; throws
/// std::runtime_error naming what it cannot write. The recordings are the caller's to write (as bags).
void WriteCaseFiles(const std::string& dir, const ConcealedCase& c);

}  // namespace granular_hopper::diagnosis
