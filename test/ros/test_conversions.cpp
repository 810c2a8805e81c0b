// Round trips between the core's types and ROS messages; no master needed.
#include <gtest/gtest.h>

#include <cmath>

#include <xmlrpcpp/XmlRpcValue.h>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/yaml_reader.h"
#include "granular_hopper/plate_scenario.h"
#include "granular_hopper/ros/conversions.h"
#include "granular_hopper/ros/kickoff_results.h"
#include "granular_hopper/ros/xmlrpc_yaml.h"

namespace granular_hopper_ros {
namespace {

std_msgs::Header Header() {
  std_msgs::Header h;
  h.stamp = ToRosTime(1234567890123LL);
  h.frame_id = "world";
  return h;
}

TEST(Conversions, KickoffProfileRoundTripsHalfSineAndSampled) {
  const auto half = core::PaperProfile(core::DegToRad(60.0));
  EXPECT_EQ(FromMsg(ToMsg(half, Header())), half);
  const auto sampled = core::KickoffProfile::Sampled({0.0, 0.02, 0.05}, {0.0, 300.0, 0.0}, 0.7);
  const auto msg = ToMsg(sampled, Header());
  EXPECT_EQ(msg.header.frame_id, "world");
  EXPECT_EQ(FromMsg(msg), sampled);
}

TEST(Conversions, KickoffMessageWithNaNOrNegativeValuesIsRefusedNamingTheField) {
  auto msg = ToMsg(core::PaperProfile(1.0), Header());
  msg.f_max = std::nan("");
  try {
    FromMsg(msg);
    FAIL();
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("f_max = nan"), std::string::npos) << e.what();
  }
  msg = ToMsg(core::PaperProfile(1.0), Header());
  msg.t_end = -0.1;
  EXPECT_THROW(FromMsg(msg), core::InvalidArgument);
  msg = ToMsg(core::PaperProfile(1.0), Header());
  msg.angle = 2.0;
  EXPECT_THROW(FromMsg(msg), core::InvalidArgument);
  msg = ToMsg(core::KickoffProfile::Sampled({0.0, 0.1}, {1.0, 2.0}, 1.0), Header());
  msg.t_end = std::nan("");  // ignored by the sampled shape, but still refused
  EXPECT_THROW(FromMsg(msg), core::InvalidArgument);
  msg.t_end = 0.1;
  msg.forces[1] = -3.0;
  EXPECT_THROW(FromMsg(msg), core::InvalidArgument);
}

// Every refusal the conversions can raise names the command's field, for /kickoff_result.
TEST(Conversions, EachKickoffRefusalNamesItsField) {
  auto refusal = [](const granular_hopper::KickoffProfile& msg) {
    try {
      FromPlateMsg(msg);
    } catch (const core::InvalidArgument& e) {
      return KickoffFieldOf(e.what());
    }
    return std::string("(accepted)");
  };
  const auto good = ToMsg(core::PaperProfile(1.0), Header());
  EXPECT_EQ(refusal(good), "(accepted)");
  auto m = good;
  m.f_max = std::nan("");
  EXPECT_EQ(refusal(m), "f_max");
  m = good;
  m.t_end = -1.0;
  EXPECT_EQ(refusal(m), "t_end");
  m = good;
  m.angle = 0.0;
  EXPECT_EQ(refusal(m), "angle");
  m = good;
  m.drive = 9;
  EXPECT_EQ(refusal(m), "drive");
  m = ToMsg(core::KickoffProfile::Sampled({0.0, 0.1}, {1.0, 2.0}, 1.0), Header());
  auto t = m;
  t.times[1] = 0.0;
  EXPECT_EQ(refusal(t), "times");
  t = m;
  t.times.push_back(0.2);
  EXPECT_EQ(refusal(t), "times");  // lengths differ: the samples' times are the field at fault
  t = m;
  t.forces[0] = -1.0;
  EXPECT_EQ(refusal(t), "forces");
  EXPECT_EQ(KickoffFieldOf("something else: 3"), "");
  EXPECT_EQ(KickoffFieldOf("kick-off f_maxima = 3"), "");
}

TEST(Conversions, TimeRoundTripsExactly) {
  for (std::int64_t ns : {1000000000LL, 1000010000LL, 4000000000123456789LL}) {
    EXPECT_EQ(ToNanoseconds(ToRosTime(ns)), ns);
  }
  EXPECT_EQ(SecondsToNanoseconds(1e-5), 10000);
  EXPECT_THROW(SecondsToNanoseconds(-1.0), core::InvalidArgument);
}

TEST(Conversions, VectorRoundTrip) {
  const Eigen::Vector3d v(1.5, -2.25, 1e-9);
  EXPECT_EQ(FromVector3Msg(ToVector3Msg(v)), v);
}

TEST(Conversions, PlateStateMessagesCarryEveryFaceAndEquationThree) {
  core::PlateState s;
  s.p_WPo_m = {0.05, 0.0, -0.0866};
  s.v_WPo_mps = {0.5, 0.0, -0.866};
  s.face(core::PlateFace::kBottom).normal_W = {0.0, 0.0, 400.0};
  s.face(core::PlateFace::kBottom).tangential_W = {-60.0, 0.0, 0.0};
  s.face(core::PlateFace::kFront).normal_W = {-12.0, 0.0, 0.0};
  s.face(core::PlateFace::kRight).tangential_W = {0.0, 0.0, 3.0};
  s.n_bottom_N = 400.0;
  s.f_friction_N = 60.0;
  s.F_Po_W_N = {-72.0, 0.0, 403.0};
  s.drive_force_N = 250.0;
  const auto c = ToPlateContactMsg(s, Header());
  EXPECT_EQ(c.bottom.normal.z, 400.0);
  EXPECT_EQ(c.bottom.tangential.x, -60.0);
  EXPECT_EQ(c.front.normal.x, -12.0);
  EXPECT_EQ(c.right.tangential.z, 3.0);
  EXPECT_DOUBLE_EQ(c.mu_eff, 0.15);
  s.n_bottom_N = 0.0;
  EXPECT_TRUE(std::isnan(ToPlateContactMsg(s, Header()).mu_eff));

  EXPECT_EQ(ToPoseMsg(s, Header()).pose.position.z, -0.0866);
  EXPECT_EQ(ToPoseMsg(s, Header()).pose.orientation.w, 1.0);
  EXPECT_EQ(ToTwistMsg(s, Header()).twist.linear.z, -0.866);
  EXPECT_EQ(ToTerrainWrenchMsg(s, Header()).wrench.force.z, 403.0);
  const auto cmd = ToCommandWrenchMsg(s, Eigen::Vector3d(0.5, 0.0, -std::sqrt(0.75)), Header());
  EXPECT_DOUBLE_EQ(cmd.wrench.force.x, 125.0);
  EXPECT_EQ(ToTransformMsg(s, Header(), "plate").child_frame_id, "plate");
  EXPECT_EQ(ToTransformMsg(s, Header(), "plate").transform.translation.x, 0.05);
}

TEST(Conversions, HopMetricsRoundTripAndNaNForRobotOnlyFields) {
  core::HopMetrics h;
  h.phase = core::HopPhase::kUnloading;
  h.time_s = 0.07;
  h.depth_m = 0.09;
  h.axis_travel_m = 0.104;
  h.slip_m = 0.052;
  h.intrusion_speed_mps = 1.1;
  h.peak_intrusion_speed_mps = 1.5;
  h.mu_eff = 0.5;
  h.mean_mu_eff = 0.49;
  h.added_mass_kg = 0.03;
  const auto msg = ToMsg(h, 3, true, Header());
  EXPECT_EQ(msg.phase, granular_hopper::HopMetrics::PHASE_UNLOADING);
  EXPECT_EQ(msg.phase_name, "unloading");
  EXPECT_EQ(msg.trial, 3u);
  EXPECT_TRUE(msg.final);
  EXPECT_TRUE(std::isnan(msg.efficiency));
  EXPECT_TRUE(std::isnan(msg.takeoff_velocity.x));
  const core::HopMetrics back = FromMsg(msg);
  EXPECT_EQ(back.phase, h.phase);
  EXPECT_EQ(back.depth_m, h.depth_m);
  EXPECT_EQ(back.mean_mu_eff, h.mean_mu_eff);
  EXPECT_EQ(back.added_mass_kg, h.added_mass_kg);
  auto bad = msg;
  bad.phase = 9;
  EXPECT_THROW(FromMsg(bad), core::InvalidArgument);
}

TEST(Conversions, PhaseConstantsMatchTheCore) {
  EXPECT_EQ(granular_hopper::HopMetrics::PHASE_IDLE, static_cast<int>(core::HopPhase::kIdle));
  EXPECT_EQ(granular_hopper::HopMetrics::PHASE_LOADING, static_cast<int>(core::HopPhase::kLoading));
  EXPECT_EQ(granular_hopper::HopMetrics::PHASE_REBOUND, static_cast<int>(core::HopPhase::kRebound));
  EXPECT_EQ(granular_hopper::HopMetrics::PHASE_REST, static_cast<int>(core::HopPhase::kRest));
}

TEST(XmlRpcYaml, ParameterTreeLoadsLikeTheYamlFile) {
  XmlRpc::XmlRpcValue tree;
  tree["plate"]["mass"] = 0.7;
  tree["terrain"]["spring"]["stiffness"] = 400;  // rosparam gives ints for whole numbers
  tree["terrain"]["friction"]["enabled"] = true;
  tree["terrain"]["friction"]["mode"] = std::string("table");
  tree["terrain"]["friction"]["table"]["angle_deg"][0] = 30.0;
  tree["terrain"]["friction"]["table"]["angle_deg"][1] = 60;
  tree["terrain"]["friction"]["table"]["mu"][0] = 0.4;
  tree["terrain"]["friction"]["table"]["mu"][1] = 0.1;
  const auto sc = granular_hopper::LoadPlateScenario(ToYaml(tree), "params");
  EXPECT_EQ(sc.plate.mass_kg, 0.7);
  EXPECT_EQ(sc.terrain.spring.stiffness_N_per_m, 400.0);
  EXPECT_EQ(sc.terrain.friction.mode, "table");
  EXPECT_EQ(sc.terrain.friction.table_angle_deg, (std::vector<double>{30.0, 60.0}));

  XmlRpc::XmlRpcValue typo;
  typo["plate"]["mas"] = 0.7;
  EXPECT_THROW(granular_hopper::LoadPlateScenario(ToYaml(typo), "params"), core::ConfigError);
  XmlRpc::XmlRpcValue wrong_type;
  wrong_type["plate"]["mass"] = std::string("heavy");
  EXPECT_THROW(granular_hopper::LoadPlateScenario(ToYaml(wrong_type), "params"), core::ConfigError);
}

}  // namespace
}  // namespace granular_hopper_ros
