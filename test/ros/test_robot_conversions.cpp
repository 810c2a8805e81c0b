// The robot's message conversions: planar poses, frames, joint states, wrenches, metrics; no master needed.
#include <gtest/gtest.h>

#include <cmath>

#include "../test_util.h"
#include "granular_hopper/core/errors.h"
#include "granular_hopper/robot_scenario.h"
#include "granular_hopper/ros/conversions.h"
#include "granular_hopper/ros/robot_conversions.h"

namespace granular_hopper_ros {
namespace {

using robot::LegLink;
using robot::Vec2;

using gh_test::ErrorOf;

// A hop of the shipped robot, a few milliseconds into the stroke (foot loaded, leg moving).
struct HopFixture {
  granular_hopper::RobotScenario scenario =
      granular_hopper::LoadRobotScenarioFile(std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/config/robot_rom.yaml");
  robot::HopperDynamics dynamics{granular_hopper::MakeHopperParams(scenario)};
  robot::Hop hop{dynamics, scenario.kick_angle_rad, robot::LegDrive::kSpring, std::nullopt, scenario.hop};
  HopFixture() {
    for (int i = 0; i < 400; ++i) hop.Step();
  }
};

TEST(RobotConversions, PlanarPoseRoundTripsAndOffPlanePosesAreRefused) {
  for (double angle : {0.0, 0.3, -1.2, 3.0}) {
    const robot::LinkPose2 p{Vec2(0.1, -0.02), angle};
    const geometry_msgs::Pose m = ToPoseMsg(p);
    EXPECT_EQ(m.position.y, 0.0);
    // Nose up (CCW in x-z) is a negative rotation about +y (REP 103).
    if (angle > 0.0 && angle < M_PI) {
      EXPECT_LT(m.orientation.y, 0.0);
    }
    const robot::LinkPose2 back = FromPoseMsg(m);
    EXPECT_NEAR(back.p_m.x(), 0.1, 1e-15);
    EXPECT_NEAR(back.p_m.y(), -0.02, 1e-15);
    EXPECT_NEAR(std::remainder(back.angle_rad - angle, 2 * M_PI), 0.0, 1e-12);
  }
  geometry_msgs::Pose off = ToPoseMsg({Vec2(0.0, 0.0), 0.0});
  off.position.y = 0.5;
  EXPECT_NE(ErrorOf([&] { FromPoseMsg(off); }).find("leaves the robot's x-z plane"), std::string::npos);
}

TEST(RobotConversions, DriveAndLegCommandAreValidatedNamingTheValue) {
  granular_hopper::KickoffProfile k;
  k.drive = granular_hopper::KickoffProfile::DRIVE_DEFAULT;
  EXPECT_EQ(RobotDriveOf(k, robot::LegDrive::kSpring), robot::LegDrive::kSpring);
  k.drive = granular_hopper::KickoffProfile::DRIVE_FORCE_PROFILE;
  EXPECT_EQ(RobotDriveOf(k, robot::LegDrive::kSpring), robot::LegDrive::kForceProfile);
  k.drive = granular_hopper::KickoffProfile::DRIVE_SPRING;
  EXPECT_EQ(RobotDriveOf(k, robot::LegDrive::kForceProfile), robot::LegDrive::kSpring);
  // A plate has no spring.
  k.f_max = 500.0;
  k.t_end = 0.1;
  k.angle = 1.0;
  EXPECT_NE(ErrorOf([&] { FromPlateMsg(k); }).find("(spring release) needs the robot"), std::string::npos);
  k.drive = 9;
  EXPECT_NE(ErrorOf([&] { RobotDriveOf(k, robot::LegDrive::kSpring); }).find("kick-off drive = 9 is out of range"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { FromPlateMsg(k); }).find("kick-off drive = 9 is out of range"), std::string::npos);

  granular_hopper::LegCommand c;
  c.leg_force = -150.0;
  EXPECT_EQ(FromMsg(c, 200.0), -150.0);
  c.leg_force = 250.0;
  EXPECT_NE(ErrorOf([&] { FromMsg(c, 200.0); }).find("leg_force = 250 N is out of range: expected [-200, 200] N"),
            std::string::npos);
  c.leg_force = std::nan("");
  EXPECT_NE(ErrorOf([&] { FromMsg(c, 200.0); }).find("leg_force = nan N"), std::string::npos);
}

TEST(RobotConversions, TfTreeFollowsTheUrdfWithPrefixAndWorldFrame) {
  HopFixture f;
  const robot::HopSample s = f.hop.Sample();
  const RobotFrameIds frames = MakeRobotFrameIds(f.dynamics.params().model, "map", "rover1");
  const tf2_msgs::TFMessage tf = ToTfMsg(s, frames, ToRosTime(5));
  ASSERT_EQ(tf.transforms.size(), 2u + robot::kNumLegLinks);
  EXPECT_EQ(tf.transforms[0].header.frame_id, "map");
  EXPECT_EQ(tf.transforms[0].child_frame_id, "rover1/base_link");
  const auto& foot = tf.transforms[1 + static_cast<int>(LegLink::kFoot)];
  EXPECT_EQ(foot.header.frame_id, "rover1/shin");
  EXPECT_EQ(foot.child_frame_id, "rover1/foot");
  // Composing the chain world -> base -> thigh -> knee -> shin -> foot gives the foot's world pose.
  robot::LinkPose2 X = FromPoseMsg(ToPoseMsg(s.k.body));
  for (LegLink l : {LegLink::kThigh, LegLink::kKnee, LegLink::kShin, LegLink::kFoot}) {
    const auto& t = tf.transforms[1 + static_cast<int>(l)].transform;
    geometry_msgs::Pose p;
    p.position.x = t.translation.x;
    p.position.z = t.translation.z;
    p.orientation = t.rotation;
    const robot::LinkPose2 rel = FromPoseMsg(p);
    X = {X.p_m + robot::Rotate(X.angle_rad, rel.p_m), X.angle_rad + rel.angle_rad};
  }
  const robot::LinkPose2& want = s.k.leg[static_cast<int>(LegLink::kFoot)];
  EXPECT_NEAR((X.p_m - want.p_m).norm(), 0.0, 1e-12);
  EXPECT_NEAR(std::remainder(X.angle_rad - want.angle_rad, 2 * M_PI), 0.0, 1e-12);
  // foot -> sole lands on the sole centre, axes of the foot.
  const auto& sole = tf.transforms.back();
  EXPECT_EQ(sole.header.frame_id, "rover1/foot");
  EXPECT_EQ(sole.child_frame_id, "rover1/sole");
  EXPECT_EQ(sole.transform.rotation.w, 1.0);
  const Vec2 p_sole =
      X.p_m + robot::Rotate(X.angle_rad, Vec2(sole.transform.translation.x, sole.transform.translation.z));
  EXPECT_NEAR((p_sole - s.k.p_W_sole_centre).norm(), 0.0, 1e-12);
  EXPECT_NEAR(
      (Vec2(sole.transform.translation.x, sole.transform.translation.z) - f.dynamics.params().model.p_F_sole_centre_m)
          .norm(),
      0.0, 1e-9);

  const sensor_msgs::JointState js = ToJointStateMsg(s, f.dynamics.params().model, ToRosTime(5));
  ASSERT_EQ(js.name.size(), static_cast<std::size_t>(robot::kNumLegLinks));
  EXPECT_EQ(js.name[0], "hip");
  EXPECT_EQ(js.name[5], "ankle");
  EXPECT_EQ(js.position.size(), js.name.size());
}

TEST(RobotConversions, FootWrenchStateAndMetricsCarryTheSample) {
  HopFixture f;
  const robot::HopSample s = f.hop.Sample();
  ASSERT_TRUE(s.contact.in_contact);
  std_msgs::Header h;
  h.frame_id = "world";
  h.stamp = ToRosTime(7);
  const auto w = ToFootWrenchMsg(s, h);
  EXPECT_EQ(w.wrench.force.z, s.contact.n_N);
  EXPECT_EQ(w.wrench.force.x, s.contact.f_friction_N);
  // The moment about the sole centre (counter-clockwise in x-z is -y): on the ROM, the force at the centre of
  // pressure (the sample's sole centre is the step's end, the contact's its start: a few micrometres apart).
  EXPECT_EQ(w.wrench.torque.y, -s.contact.moment_So_Nm);
  const Vec2 r = s.contact.p_W_pressure - s.k.p_W_sole_centre;
  EXPECT_NEAR(w.wrench.torque.y, r.y() * s.contact.f_friction_N - r.x() * s.contact.n_N, 1e-4 * s.contact.n_N + 1e-9);
  // In the sole frame: the same force in the foot's axes, the same moment.
  const auto ws = ToSoleWrenchMsg(s, h);
  const double a = s.k.leg[static_cast<int>(LegLink::kFoot)].angle_rad;
  const Vec2 back = robot::Rotate(a, Vec2(ws.wrench.force.x, ws.wrench.force.z));
  EXPECT_NEAR(back.x(), w.wrench.force.x, 1e-9);
  EXPECT_NEAR(back.y(), w.wrench.force.z, 1e-9);
  EXPECT_EQ(ws.wrench.torque.y, w.wrench.torque.y);
  const auto leg = ToLegWrenchMsg(s, h);
  EXPECT_NEAR(std::hypot(leg.wrench.force.x, leg.wrench.force.z), std::abs(s.leg_force_N + s.leg_command_N), 1e-9);

  const granular_hopper::HopperState st = ToHopperStateMsg(s, 3, h);
  EXPECT_EQ(st.trial, 3u);
  EXPECT_EQ(st.phase, granular_hopper::HopMetrics::PHASE_STANCE);
  EXPECT_EQ(st.foot_normal_force, s.contact.n_N);
  EXPECT_EQ(st.leg_opening, s.beta_rad);
  EXPECT_NEAR(st.com.z, s.k.p_W_com.y(), 0.0);

  // Before take-off: take-off and flight figures NaN, running figures set, plate-only fields NaN.
  const auto m = ToMsg(f.hop.result(), s, f.hop.ReleaseSoleX(), 3, false, h);
  EXPECT_EQ(m.phase_name, "stance");
  EXPECT_TRUE(std::isnan(m.efficiency) && std::isnan(m.takeoff_time) && std::isnan(m.landing_x));
  EXPECT_TRUE(std::isnan(m.axis_travel) && std::isnan(m.added_mass));
  EXPECT_GT(m.energy_used, 0.0);
  EXPECT_EQ(m.depth, f.hop.result().sinkage_m);
  // After landing: every figure of the result.
  while (!f.hop.Done()) f.hop.Step();
  const robot::HopSample end = f.hop.FlightSample(f.hop.Touchdown());
  EXPECT_EQ(end.phase, robot::RobotPhase::kLanded);
  const auto done = ToMsg(f.hop.result(), end, f.hop.ReleaseSoleX(), 3, true, h);
  EXPECT_EQ(done.phase, granular_hopper::HopMetrics::PHASE_LANDED);
  EXPECT_EQ(done.efficiency, f.hop.result().efficiency);
  EXPECT_EQ(done.landing_x, f.hop.result().landing_x_m);
  EXPECT_EQ(done.takeoff_velocity.z, f.hop.result().takeoff_velocity_mps.y());
  EXPECT_EQ(done.slip, f.hop.result().slip_m);
  EXPECT_EQ(done.touchdown_pitch, f.hop.result().touchdown_pitch_rad);
  EXPECT_EQ(done.takeoff_pitch_rate, f.hop.result().takeoff_pitch_rate_radps);
  EXPECT_EQ(done.landing, f.hop.result().lands_upright ? granular_hopper::HopMetrics::LANDING_ON_FOOT
                                                       : granular_hopper::HopMetrics::LANDING_NOT_ON_FOOT);
  EXPECT_EQ(m.landing, granular_hopper::HopMetrics::LANDING_UNKNOWN);
}

TEST(RobotConversions, ImuRoundTripsWithTheRateAboutMinusYAndNoOrientation) {
  robot::ImuReading r;
  r.f_B_mps2 = Vec2(1.5, 9.0);
  r.w_B_radps = 0.7;  // nose up
  std_msgs::Header h;
  h.frame_id = "base_link";
  const sensor_msgs::Imu m = ToImuMsg(r, h);
  EXPECT_EQ(m.header.frame_id, "base_link");
  EXPECT_EQ(m.linear_acceleration.x, 1.5);
  EXPECT_EQ(m.linear_acceleration.z, 9.0);
  EXPECT_EQ(m.angular_velocity.y, -0.7);  // a nose-up rate turns about -y (REP 103)
  EXPECT_EQ(m.orientation_covariance[0], -1.0);
  const robot::ImuReading back = FromImuMsg(m);
  EXPECT_EQ(back.AsVector(), r.AsVector());
  sensor_msgs::Imu bad = m;
  bad.linear_acceleration.z = std::nan("");
  EXPECT_NE(ErrorOf([&] { FromImuMsg(bad); }).find("not finite"), std::string::npos);
}

TEST(RobotConversions, PlateMetricsLeaveEveryRobotFieldNaN) {
  const auto m = ToMsg(core::HopMetrics{}, 1, false, std_msgs::Header());
  for (double v :
       {m.efficiency, m.takeoff_angle, m.takeoff_time, m.energy_used, m.peak_foot_force, m.jump_height, m.jump_distance,
        m.landing_x, m.flight_time, m.takeoff_velocity.x, m.takeoff_pitch_rate, m.touchdown_pitch}) {
    EXPECT_TRUE(std::isnan(v));
  }
  EXPECT_EQ(m.landing, granular_hopper::HopMetrics::LANDING_UNKNOWN);
}

}  // namespace
}  // namespace granular_hopper_ros
