// Message and recording mutants, as a tester of trusted simulators sends them: every field of the commands the
// simulator takes (KickoffProfile on the plate's and the robot's paths, LegCommand, Imu) and of the recording bags the
// diagnosis reads, replaced by NaN, infinities, huge, negative and zero values, arrays of the wrong shape, bags cut
// short or of the wrong kind. Nothing may crash or throw anything but the two errors the nodes report
// (core::InvalidArgument, std::runtime_error for an unreadable bag); a refusal names its field or topic; what is
// accepted lies inside the documented ranges. Prints the counts.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/WrenchStamped.h>
#include <granular_hopper/KickoffProfile.h>
#include <granular_hopper/LegCommand.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/String.h>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/diagnosis/concealed.h"
#include "granular_hopper/diagnosis/dataset.h"
#include "granular_hopper/diagnosis/model.h"
#include "granular_hopper/ros/conversions.h"
#include "granular_hopper/ros/recording_bag.h"
#include "granular_hopper/ros/robot_conversions.h"

namespace granular_hopper_ros {
namespace {

namespace diagnosis = granular_hopper::diagnosis;
using Msg = granular_hopper::KickoffProfile;

const std::string kSource = GRANULAR_HOPPER_SOURCE_DIR;
const double kNan = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();
// What a typo or a broken tool writes into a number.
const std::vector<double> kBadNumbers{kNan, kInf, -kInf, 1e300, -1e300, -1.0, 0.0, 1e-300, 2e4};

struct Counts {
  int tried = 0, accepted = 0, refused_named = 0;
  void Print(const char* what) const {
    std::printf("[ measure  ] %s: %d inputs, %d accepted inside the documented ranges, %d refused naming the field\n",
                what, tried, accepted, refused_named);
  }
};

// Runs `use` on one mutant. A refusal must be an InvalidArgument (or, for a bag, a runtime_error) whose message holds
// every word of `names`; an acceptance must pass `in_range`.
void Try(Counts& c, const std::string& mutant, const std::vector<std::string>& names, const std::function<void()>& use,
         bool may_accept = true) {
  ++c.tried;
  auto refused = [&](const std::string& what) {
    for (const std::string& n : names) {
      if (what.find(n) == std::string::npos) {
        ADD_FAILURE() << mutant << ": refused without naming '" << n << "': " << what;
        return;
      }
    }
    ++c.refused_named;
  };
  try {
    use();
    if (!may_accept) {
      ADD_FAILURE() << mutant << ": accepted";
      return;
    }
    ++c.accepted;
  } catch (const core::InvalidArgument& e) {
    refused(e.what());
  } catch (const std::runtime_error& e) {
    refused(e.what());
  } catch (const std::exception& e) {
    ADD_FAILURE() << mutant << ": threw an unexpected " << typeid(e).name() << ": " << e.what();
  }
}

std::string Show(double v) { return core::FormatNumber(v); }

// ---- Commands ----

Msg HalfSine() {
  Msg m;
  m.f_max = 500.0;
  m.t_end = 0.1;
  m.angle = M_PI / 3;
  m.drive = Msg::DRIVE_FORCE_PROFILE;
  return m;
}

Msg SampledProfile() {
  Msg m = HalfSine();
  m.times = {0.0, 0.05, 0.1};
  m.forces = {0.0, 500.0, 0.0};
  return m;
}

// The documented ranges of a profile the simulator runs (KickoffProfile.msg, docs/rom.md, "Inputs a real rig cannot reach").
void ExpectInRange(const core::KickoffProfile& p, const std::string& mutant) {
  EXPECT_GT(p.angle_rad(), 0.0) << mutant;
  EXPECT_LE(p.angle_rad(), M_PI / 2) << mutant;
  if (p.IsSampled()) {
    for (double t : p.times_s()) EXPECT_TRUE(t >= 0.0 && t <= core::kMaxKickDurationS) << mutant << ": t " << t;
    for (double f : p.forces_N()) EXPECT_TRUE(f >= 0.0 && f <= core::kMaxKickForceN) << mutant << ": F " << f;
  } else {
    EXPECT_TRUE(p.f_max_N() >= 0.0 && p.f_max_N() <= core::kMaxKickForceN) << mutant << ": f_max " << p.f_max_N();
    EXPECT_TRUE(p.t_end_s() > 0.0 && p.t_end_s() <= core::kMaxKickDurationS) << mutant << ": t_end " << p.t_end_s();
  }
}

struct KickoffMutant {
  std::string name, field;
  Msg msg;
};

std::vector<KickoffMutant> KickoffMutants() {
  std::vector<KickoffMutant> out;
  for (double v : kBadNumbers) {
    for (const Msg& base : {HalfSine(), SampledProfile()}) {
      const std::string shape = base.times.empty() ? "half sine" : "sampled";
      Msg m = base;
      m.f_max = v;
      out.push_back({shape + " f_max = " + Show(v), "f_max", m});
      m = base;
      m.t_end = v;
      out.push_back({shape + " t_end = " + Show(v), "t_end", m});
      m = base;
      m.angle = v;
      out.push_back({shape + " angle = " + Show(v), "angle", m});
    }
    Msg m = SampledProfile();
    m.times[1] = v;
    out.push_back({"times[1] = " + Show(v), "times", m});
    m = SampledProfile();
    m.forces[1] = v;
    out.push_back({"forces[1] = " + Show(v), "forces", m});
  }
  for (int d : {3, 7, 255}) {
    Msg m = HalfSine();
    m.drive = static_cast<std::uint8_t>(d);
    out.push_back({"drive = " + std::to_string(d), "drive", m});
  }
  Msg m = SampledProfile();
  m.forces.pop_back();
  out.push_back({"forces shorter than times", "forces", m});
  m = SampledProfile();
  m.forces.clear();
  out.push_back({"times without forces", "forces", m});
  m = SampledProfile();
  m.times.clear();
  out.push_back({"forces without times", "times", m});
  m = SampledProfile();
  m.times = {0.0};
  m.forces = {10.0};
  out.push_back({"one sample", "samples", m});
  m = SampledProfile();
  m.times = {0.0, 0.1, 0.05};
  out.push_back({"times not increasing", "times", m});
  m = SampledProfile();
  m.times = {0.0, 0.0, 0.1};
  out.push_back({"a repeated time", "times", m});
  m = SampledProfile();
  m.times.assign(1000001, 0.0);
  m.forces.assign(1000001, 0.0);
  for (std::size_t i = 0; i < m.times.size(); ++i) m.times[i] = 1e-6 * static_cast<double>(i);
  out.push_back({"a million and one samples", "samples", m});
  return out;
}

TEST(MessageFuzz, KickoffProfilesAreRefusedByFieldOrRunInsideTheirRanges) {
  Counts c;
  for (const KickoffMutant& k : KickoffMutants()) {
    Try(c, "plate: " + k.name, {k.field}, [&] { ExpectInRange(FromPlateMsg(k.msg), "plate: " + k.name); });
    for (robot::LegDrive configured : {robot::LegDrive::kSpring, robot::LegDrive::kForceProfile}) {
      const std::string name =
          std::string(configured == robot::LegDrive::kSpring ? "spring" : "actuator") + " robot: " + k.name;
      Try(c, name, {k.field}, [&] {
        const RobotKickoff r = RobotKickoffFromMsg(k.msg, configured);
        EXPECT_GT(r.angle_rad, 0.0) << name;
        EXPECT_LE(r.angle_rad, M_PI / 2) << name;
        // The mutants ask for the actuator: a spring release (whose profile fields are documented as ignored) only
        // comes from DRIVE_DEFAULT, which none of them sends.
        ASSERT_TRUE(r.profile.has_value()) << name;
        ExpectInRange(*r.profile, name);
      });
    }
  }
  // A spring release reads only the angle: its profile fields are ignored, as KickoffProfile.msg says.
  Msg spring = HalfSine();
  spring.drive = Msg::DRIVE_SPRING;
  spring.f_max = kNan;
  Try(c, "spring release with f_max = nan", {},
      [&] { EXPECT_FALSE(RobotKickoffFromMsg(spring, robot::LegDrive::kForceProfile).profile.has_value()); });
  spring.angle = 0.0;
  Try(
      c, "spring release at angle 0", {"angle"}, [&] { RobotKickoffFromMsg(spring, robot::LegDrive::kSpring); }, false);
  // A plate has no spring.
  Try(
      c, "plate: spring drive", {"drive"}, [&] { FromPlateMsg(spring); }, false);
  c.Print("KickoffProfile");
  EXPECT_GE(c.tried, 100);
  EXPECT_GT(c.refused_named, c.tried / 2);
}

TEST(MessageFuzz, LegCommandsAndImuReadingsAreRefusedByField) {
  Counts c;
  constexpr double kMaxLegForce = 2000.0;  // the simulator's default ~max_leg_force
  for (double v : kBadNumbers) {
    for (double scale : {1.0, kMaxLegForce}) {
      granular_hopper::LegCommand m;
      m.leg_force = v * scale;
      Try(c, "leg_force = " + Show(m.leg_force), {"leg_force"}, [&] {
        const double f = FromMsg(m, kMaxLegForce);
        EXPECT_LE(std::abs(f), kMaxLegForce);
      });
    }
  }
  for (double v : kBadNumbers) {
    for (int field = 0; field < 3; ++field) {
      sensor_msgs::Imu m;
      m.linear_acceleration.z = 9.81;
      double* slot =
          field == 0 ? &m.linear_acceleration.x : (field == 1 ? &m.linear_acceleration.z : &m.angular_velocity.y);
      *slot = v;
      const char* name = field == 2 ? "angular_velocity" : "linear_acceleration";
      Try(c, std::string(name) + " = " + Show(v), {name}, [&] {
        const robot::ImuReading r = FromImuMsg(m);
        EXPECT_TRUE(r.f_B_mps2.allFinite() && std::isfinite(r.w_B_radps));
      });
    }
  }
  c.Print("LegCommand and Imu");
  EXPECT_GT(c.refused_named, 0);
}

// ---- Recording bags ----

std::string TempPath(const std::string& name) {
  return "/tmp/granular_hopper_fuzz_" + std::to_string(::getpid()) + "_" + name;
}

// Copies `in` to `out`, each message of `topic` through `edit`: the n-th one (n = -1: every one) is instantiated as T
// and edited; a message for which `edit` returns false is dropped.
template <typename T>
void CopyEditing(const std::string& in, const std::string& out, const std::string& topic, int n,
                 const std::function<bool(T&)>& edit) {
  rosbag::Bag src(in, rosbag::bagmode::Read), dst(out, rosbag::bagmode::Write);
  int k = 0;
  for (const rosbag::MessageInstance& m : rosbag::View(src)) {
    if (m.getTopic() == topic && (n < 0 || k++ == n)) {
      auto msg = m.instantiate<T>();
      ASSERT_TRUE(msg) << topic << " holds " << m.getDataType();
      if (edit(*msg)) dst.write(topic, m.getTime(), *msg);
      continue;
    }
    dst.write(m.getTopic(), m.getTime(), m);
  }
}

// The pipeline hop_diagnose runs on its bags before the analysis: read, align, and the dataset the fit takes.
void ReadLikeTheDiagnosis(const std::string& bag) {
  RecordingBags read = ReadRecordingBags({bag}, 1e-3);
  std::vector<diagnosis::AlignedTrial> trials = std::move(read.plate_trials);
  for (const diagnosis::HopRecording& r : read.hops) {
    for (auto& t : diagnosis::AlignHops(r, 1e-3)) trials.push_back(std::move(t));
  }
  diagnosis::MakeDataset(trials);
}

struct BagMutant {
  std::string name;
  std::vector<std::string> names;  // the words its refusal must hold (the bag's path is added)
  std::function<void(const std::string& in, const std::string& out)> make;
  bool may_accept = false;
};

template <typename T>
BagMutant Field(const std::string& topic, const std::string& field, double v, void (*set)(T&, double), int index = 5) {
  return {topic + " " + field + " = " + Show(v), {topic}, [=](const std::string& in, const std::string& out) {
            CopyEditing<T>(in, out, topic, index, [&](T& m) {
              set(m, v);
              return true;
            });
          }};
}

BagMutant Drop(const std::vector<std::string>& topics, bool may_accept, const std::vector<std::string>& names) {
  std::string name;
  for (const std::string& t : topics) name += (name.empty() ? "without " : " and ") + t;
  return {name, names,
          [=](const std::string& in, const std::string& out) {
            rosbag::Bag src(in, rosbag::bagmode::Read), dst(out, rosbag::bagmode::Write);
            for (const rosbag::MessageInstance& m : rosbag::View(src)) {
              if (std::find(topics.begin(), topics.end(), m.getTopic()) == topics.end())
                dst.write(m.getTopic(), m.getTime(), m);
            }
          },
          may_accept};
}

BagMutant WrongType(const std::string& topic) {
  return {
      topic + " as std_msgs/String", {topic, "std_msgs/String"}, [=](const std::string& in, const std::string& out) {
        rosbag::Bag src(in, rosbag::bagmode::Read), dst(out, rosbag::bagmode::Write);
        for (const rosbag::MessageInstance& m : rosbag::View(src)) {
          if (m.getTopic() != topic) {
            dst.write(m.getTopic(), m.getTime(), m);
            continue;
          }
          std_msgs::String s;
          s.data = "not a pose";
          dst.write(topic, m.getTime(), s);
        }
      }};
}

// The file cut to `fraction` of its bytes, as a logger killed mid-write or a copy that did not finish leaves it.
BagMutant Truncated(double fraction) {
  return {"cut to " + Show(fraction * 100) + " % of its bytes", {}, [=](const std::string& in, const std::string& out) {
            std::ifstream src(in, std::ios::binary);
            std::string bytes((std::istreambuf_iterator<char>(src)), std::istreambuf_iterator<char>());
            std::ofstream(out, std::ios::binary) << bytes.substr(0, static_cast<std::size_t>(fraction * bytes.size()));
          }};
}

BagMutant NotABag(const std::string& what, const std::string& content) {
  return {what, {}, [=](const std::string&, const std::string& out) { std::ofstream(out) << content; }};
}

template <typename T>
void SetStampBackwards(T& m, double) {
  m.header.stamp = ros::Time(1.0);
}

std::vector<BagMutant> HopBagMutants() {
  using Pose = geometry_msgs::PoseStamped;
  using Wrench = geometry_msgs::WrenchStamped;
  std::vector<BagMutant> out;
  for (double v : {kNan, kInf, 1e300}) {
    out.push_back(Field<Pose>("/hopper/body_pose", "position.x", v, [](Pose& m, double x) { m.pose.position.x = x; }));
    out.push_back(Field<Pose>("/hopper/body_pose", "position.z", v, [](Pose& m, double x) { m.pose.position.z = x; }));
    out.push_back(
        Field<Pose>("/hopper/body_pose", "orientation.w", v, [](Pose& m, double x) { m.pose.orientation.w = x; }));
    out.push_back(Field<Pose>("/hopper/foot_pose", "position.z", v, [](Pose& m, double x) { m.pose.position.z = x; }));
    out.push_back(
        Field<Wrench>("/hopper/foot_wrench", "force.z", v, [](Wrench& m, double x) { m.wrench.force.z = x; }));
    out.push_back(
        Field<Wrench>("/hopper/foot_wrench", "torque.y", v, [](Wrench& m, double x) { m.wrench.torque.y = x; }));
    out.push_back(Field<sensor_msgs::Imu>("/hopper/imu", "linear_acceleration.z", v,
                                          [](sensor_msgs::Imu& m, double x) { m.linear_acceleration.z = x; }));
    out.push_back(Field<sensor_msgs::Imu>("/hopper/imu", "angular_velocity.y", v,
                                          [](sensor_msgs::Imu& m, double x) { m.angular_velocity.y = x; }));
    // Every message: the diagnosis reads only the leg's joint, which any one message may not be.
    out.push_back(Field<sensor_msgs::JointState>(
        "/joint_states", "position", v, [](sensor_msgs::JointState& m, double x) { m.position[0] = x; }, -1));
    out.push_back(Field<granular_hopper::LegCommand>(
        "/hopper/leg_command", "leg_force", v, [](granular_hopper::LegCommand& m, double x) { m.leg_force = x; }, 0));
    out.push_back(Field<Msg>(
        "/kickoff", "angle", v, [](Msg& m, double x) { m.angle = x; }, 0));
  }
  out.push_back(Field<Pose>("/hopper/body_pose", "zero quaternion", 0.0,
                            [](Pose& m, double) { m.pose.orientation = geometry_msgs::Quaternion(); }));
  out.push_back(Field<Pose>("/hopper/body_pose", "stamp", 0.0, SetStampBackwards<Pose>, 20));
  out.push_back(Field<sensor_msgs::Imu>("/hopper/imu", "stamp", 0.0, SetStampBackwards<sensor_msgs::Imu>, 20));
  out.push_back(Field<Msg>(
      "/kickoff", "drive", 0.0, [](Msg& m, double) { m.drive = 9; }, 0));
  out.push_back(Field<sensor_msgs::JointState>("/joint_states", "names", 0.0,
                                               [](sensor_msgs::JointState& m, double) { m.name.push_back("extra"); }));
  // The body's motion from either its pose or its IMU; without both a hop has none.
  out.push_back(Drop({"/hopper/body_pose", "/hopper/imu"}, false, {"/hopper/body_pose", "/hopper/imu"}));
  out.push_back(Drop({"/kickoff"}, false, {"/kickoff"}));
  for (const char* optional : {"/hopper/body_pose", "/hopper/foot_pose", "/hopper/foot_wrench", "/hopper/imu",
                               "/joint_states", "/hopper/leg_command", "/granular_hopper/config"}) {
    out.push_back(Drop({optional}, true, {}));
  }
  out.push_back(WrongType("/hopper/foot_wrench"));
  out.push_back(WrongType("/hopper/imu"));
  out.push_back(WrongType("/kickoff"));
  for (double f : {0.0, 0.1, 0.5, 0.9, 0.999}) out.push_back(Truncated(f));
  out.push_back(NotABag("a text file", "body_pose: 1 2 3\n"));
  return out;
}

std::vector<BagMutant> PlateBagMutants() {
  using Pose = geometry_msgs::PoseStamped;
  using Wrench = geometry_msgs::WrenchStamped;
  std::vector<BagMutant> out;
  for (double v : {kNan, -kInf, 1e300}) {
    out.push_back(Field<Wrench>("/plate/command", "force.z", v, [](Wrench& m, double x) { m.wrench.force.z = x; }));
    out.push_back(Field<Pose>("/plate/pose", "position.z", v, [](Pose& m, double x) { m.pose.position.z = x; }));
    out.push_back(
        Field<Wrench>("/plate/terrain_wrench", "force.x", v, [](Wrench& m, double x) { m.wrench.force.x = x; }));
  }
  out.push_back(Field<Pose>("/plate/pose", "stamp", 0.0, SetStampBackwards<Pose>, 20));
  out.push_back(Drop({"/plate/pose"}, false, {"/plate/pose"}));
  out.push_back(Drop({"/plate/command"}, false, {"/plate/command"}));
  out.push_back(Drop({"/plate/terrain_wrench"}, true, {}));
  out.push_back(WrongType("/plate/pose"));
  out.push_back(WrongType("/plate/command"));
  for (double f : {0.3, 0.95}) out.push_back(Truncated(f));
  return out;
}

void FuzzBags(const std::string& valid, const std::vector<BagMutant>& mutants, Counts& c) {
  ReadLikeTheDiagnosis(valid);  // the unmutated bag is read: the mutants start from a good recording
  for (std::size_t i = 0; i < mutants.size(); ++i) {
    const BagMutant& b = mutants[i];
    const std::string path = TempPath("mutant_" + std::to_string(i) + ".bag");
    b.make(valid, path);
    if (::testing::Test::HasFatalFailure()) return;
    std::vector<std::string> names = b.names;
    names.push_back(path);  // every refusal names the bag it refuses
    Try(
        c, b.name, names, [&] { ReadLikeTheDiagnosis(path); }, b.may_accept);
    std::remove(path.c_str());
  }
}

TEST(MessageFuzz, DiagnosisBagsAreRefusedByTopicAndNeverCrash) {
  Counts c;
  {
    const diagnosis::Model model = diagnosis::LoadModelFile(kSource + "/config/robot_rom.yaml");
    diagnosis::RecordOptions o;
    o.with_terrain = o.with_imu = o.with_joints = true;
    o.offset_s = 5.0;  // a bag holds no record at time 0
    diagnosis::TrialDesign d;
    d.angle_deg = 60.0;
    d.command_N = -20.0;
    d.command_start_s = 0.2;
    d.command_end_s = 0.25;
    const std::string bag = TempPath("hop.bag");
    WriteHopRecording(bag, diagnosis::SimulateHopRecording(model.robot(), d, o, bag));
    FuzzBags(bag, HopBagMutants(), c);
    std::remove(bag.c_str());
  }
  {
    const diagnosis::Model model = diagnosis::LoadModelFile(kSource + "/config/plate_rom.yaml");
    diagnosis::RecordOptions o;
    o.with_terrain = true;
    o.offset_s = 5.0;  // a bag holds no record at time 0
    const std::string bag = TempPath("plate.bag");
    WritePlateRecording(bag, diagnosis::SimulateRecording(model.plate(), diagnosis::TrialDesign{}, o, bag));
    FuzzBags(bag, PlateBagMutants(), c);
    std::remove(bag.c_str());
  }
  Try(
      c, "a missing bag", {"/nonexistent/trial.bag"}, [] { ReadLikeTheDiagnosis("/nonexistent/trial.bag"); }, false);
  c.Print("recording bags");
  EXPECT_GE(c.tried, 50);
}

}  // namespace
}  // namespace granular_hopper_ros
