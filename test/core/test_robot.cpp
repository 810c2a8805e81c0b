#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>

#include <urdf_parser/urdf_parser.h>

#include "../test_util.h"
#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/yaml_reader.h"
#include "granular_hopper/robot/hop.h"
#include "granular_hopper/robot/hopper_frames.h"
#include "granular_hopper/robot_scenario.h"

namespace granular_hopper::robot {
namespace {

const std::string kSource = GRANULAR_HOPPER_SOURCE_DIR;

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

RobotScenario Scenario() { return LoadRobotScenarioFile(kSource + "/config/robot_rom.yaml"); }

// No gravity, no terrain, no stop damping: nothing outside the robot does work on it.
RobotScenario FreeFlightScenario() {
  RobotScenario sc = Scenario();
  sc.gravity_mps2 = 0.0;
  sc.terrain.spring.enabled = sc.terrain.plasticity.enabled = sc.terrain.damper.enabled = false;
  sc.terrain.inertial.enabled = sc.terrain.friction.enabled = false;
  sc.stops.damping_Nms_per_rad = 0.0;
  return sc;
}

using gh_test::ErrorOf;

TEST(LegLinkage, ParallelogramLegKeepsTheFootLevelAndTheAnkleOnTheLegAxis) {
  const LegGeometry g;
  for (double psi : {0.0, -0.5, -1.0}) {
    LegLinkage leg(g, psi, 0.8);
    for (double beta = 0.3; beta < 1.35; beta += 0.1) {
      const LegPose p = leg.SolveOrThrow(psi, beta);
      EXPECT_NEAR(std::remainder(p[static_cast<int>(LegLink::kKnee)].angle_rad, 2 * M_PI), 0.0, 1e-9);
      EXPECT_NEAR(std::remainder(p[static_cast<int>(LegLink::kFoot)].angle_rad, 2 * M_PI), 0.0, 1e-9);
      // Diamond: the ankle lies on the axis psi from straight down, at 2 L cos(beta) from the hip.
      const Vec2 d = p[static_cast<int>(LegLink::kFoot)].p_m - g.p_BA;
      EXPECT_NEAR(d.norm(), 2.0 * g.thigh_m * std::cos(beta), 1e-12);
      EXPECT_NEAR(Angle(d), -M_PI / 2 + psi, 1e-9);
    }
  }
}

TEST(LegLinkage, ALoopThatCannotCloseIsAnErrorNamingIt) {
  LegGeometry g;
  g.upper_rocker_m = 0.01;  // 10 mm rocker cannot reach a knee 60 mm away
  const std::string e = ErrorOf([&] { LegLinkage(g, 0.0, 0.8).CheckStroke(0.0, 0.26, 1.4); });
  EXPECT_NE(e.find("upper loop"), std::string::npos) << e;
  EXPECT_NE(e.find("cannot close"), std::string::npos) << e;
  LegGeometry h;
  h.lower_rocker_m = 0.2;
  const std::string e2 = ErrorOf([&] { LegLinkage(h, 0.0, 0.8).CheckStroke(0.0, 0.26, 1.4); });
  EXPECT_NE(e2.find("lower loop"), std::string::npos) << e2;
}

TEST(HopperUrdf, LoadsTheShippedRobot) {
  const RobotScenario sc = Scenario();
  const HopperModel m = LoadHopperModelFile(sc.ResolvedUrdfPath(), sc.closures);
  EXPECT_NEAR(m.TotalMass(), 1.38, 1e-9);
  EXPECT_NEAR(m.sole_length_m, 0.150, 1e-12);
  EXPECT_NEAR(m.sole_width_m, 0.050, 1e-12);
  EXPECT_NEAR(m.geometry.thigh_m, 0.06, 1e-12);
  EXPECT_NEAR(m.p_F_sole_centre_m.y(), -0.012, 1e-12);
}

TEST(HopperUrdf, MissingElementsAreErrorsNamingThem) {
  const RobotScenario sc = Scenario();
  const std::string urdf = ReadFile(sc.ResolvedUrdfPath());
  auto load = [&](const std::string& text) { return ErrorOf([&] { LoadHopperModel(text, sc.closures); }); };
  // A link or joint the hopper needs is not there (renamed: removing it would leave a tree urdfdom rejects).
  const std::string no_shin = std::regex_replace(urdf, std::regex("\"shin\""), "\"tibia\"");
  EXPECT_NE(load(no_shin).find("has no link 'shin'"), std::string::npos) << load(no_shin);
  const std::string no_joint = std::regex_replace(urdf, std::regex("\"knee_joint\""), "\"knee_pin\"");
  EXPECT_NE(load(no_joint).find("has no joint 'knee_joint' (thigh -> knee)"), std::string::npos) << load(no_joint);
  // Inertia of the thigh removed.
  const std::string no_inertia =
      std::regex_replace(urdf, std::regex("(<link name=\"thigh\">\\s*)<inertial>[\\s\\S]*?</inertial>"), "$1");
  EXPECT_NE(load(no_inertia).find("'thigh' has no <inertial>"), std::string::npos) << load(no_inertia);
  // Foot without its collision box.
  const std::string no_box =
      std::regex_replace(urdf, std::regex("(<link name=\"foot\">[\\s\\S]*?)<collision>[\\s\\S]*?</collision>"), "$1");
  EXPECT_NE(load(no_box).find("'foot' has no <collision>"), std::string::npos) << load(no_box);
  // A joint about the wrong axis.
  const std::string bad_axis = std::regex_replace(
      urdf, std::regex("(<joint name=\"hip\"[\\s\\S]*?)<axis xyz=\"0 1 0\"/>"), "$1<axis xyz=\"1 0 0\"/>");
  EXPECT_NE(load(bad_axis).find("'hip' turns about"), std::string::npos) << load(bad_axis);
  EXPECT_NE(load("<robot").find("not valid URDF"), std::string::npos);
}

TEST(HopperConfig, BadSpringFrictionAndAngleAreRefusedWithTheirNames) {
  const std::string base = ReadFile(kSource + "/config/robot_rom.yaml");
  auto load = [&](const std::string& text) {
    return ErrorOf([&] { LoadRobotScenario(YAML::Load(text), "test", kSource + "/config"); });
  };
  const std::string neg = std::regex_replace(base, std::regex("stored_energy: 20.0"), "stored_energy: -1.0");
  EXPECT_NE(load(neg).find("spring stored_energy = -1 J"), std::string::npos) << load(neg);
  const std::string unsorted =
      std::regex_replace(base, std::regex("angle_deg: \\[30.0, 60.0\\]"), "angle_deg: [60.0, 30.0]");
  EXPECT_NE(load(unsorted).find("terrain.friction.table"), std::string::npos) << load(unsorted);
  const std::string big_mu = std::regex_replace(base, std::regex("mu: \\[0.37, 0.15\\]"), "mu: [2.5, 0.15]");
  EXPECT_NE(load(big_mu).find("[0, 2]"), std::string::npos) << load(big_mu);
  const std::string angle = std::regex_replace(base, std::regex("kick_angle_deg: 60.0"), "kick_angle_deg: 120.0");
  EXPECT_NE(load(angle).find("kick_angle_deg"), std::string::npos) << load(angle);
  // A _deg key is checked, and reported, in degrees with its key path.
  const std::string stop = std::regex_replace(base, std::regex("compression_deg: 80.0"), "compression_deg: 10.0");
  EXPECT_NE(load(stop).find("config 'robot.stops.compression_deg' = 10 deg is out of range: expected (15, 180] deg"),
            std::string::npos)
      << load(stop);
  const std::string rest = std::regex_replace(base, std::regex("rest_angle_deg: 0.0"), "rest_angle_deg: 400.0");
  EXPECT_NE(load(rest).find("'robot.spring.rest_angle_deg' = 400 deg"), std::string::npos) << load(rest);
  // More energy than the spring holds at its compression stop.
  RobotScenario sc = Scenario();
  sc.spring.stored_energy_J = 1000.0;
  const std::string e = ErrorOf([&] { HopperDynamics d(MakeHopperParams(sc)); });
  EXPECT_NE(e.find("beyond the compression stop"), std::string::npos) << e;
}

TEST(HopperConfig, AHopThatCouldTakeMoreStepsThanTheLimitIsRefused) {
  // The shipped stance limit (0.5 s) and settle (5 ms) at dt 2e-5 s: up to 25 250 steps.
  YAML::Node root = ToYaml(Scenario());
  root["simulation"]["max_steps"] = 25000;
  const std::string e = ErrorOf([&] { LoadRobotScenario(root, "test", kSource + "/config"); });
  EXPECT_NE(e.find("config 'simulation.max_steps'"), std::string::npos) << e;
  EXPECT_NE(e.find("25250 steps"), std::string::npos) << e;
  root["simulation"]["max_steps"] = 25250;
  EXPECT_EQ(LoadRobotScenario(root, "test", kSource + "/config").hop.max_steps, 25250);
  // The hop itself checks the robot's step (a DEM robot's comes from its grains).
  RobotScenario sc = Scenario();
  sc.hop.max_steps = 100;
  HopperDynamics d(MakeHopperParams(sc));
  const std::string h = ErrorOf([&] { Hop hop(d, M_PI / 3, LegDrive::kSpring, std::nullopt, sc.hop); });
  EXPECT_NE(h.find("simulation.max_steps = 100"), std::string::npos) << h;
}

TEST(HopperConfig, EffectiveConfigRoundTripsThroughYaml) {
  RobotScenario sc = Scenario();
  sc.spring.stored_energy_J = 12.5;
  sc.terrain.friction.mode = "table";
  const std::string once = core::EmitYaml(ToYaml(sc));
  const RobotScenario back = LoadRobotScenario(YAML::Load(once), "round trip", "");
  EXPECT_EQ(core::EmitYaml(ToYaml(back)), once);
  EXPECT_EQ(back.spring.stored_energy_J, 12.5);
  EXPECT_EQ(back.ResolvedUrdfPath(), sc.ResolvedUrdfPath());
}

TEST(HopperConfig, KickAngleThatLeavesTheFootAboveTheSurfaceIsRefused) {
  RobotScenario sc = Scenario();
  HopperParams p = MakeHopperParams(sc);
  // A body so deep that at a shallow kick, with the leg nearly horizontal, its underside is lower than the sole;
  // at 90 deg the leg hangs straight down and the sole is lowest.
  p.model.body_box_half_m.y() = 0.065;
  HopperDynamics robot(p);
  EXPECT_NO_THROW(robot.Stand(0.0));
  const std::string e = ErrorOf([&] { robot.Stand(-M_PI / 3); });
  EXPECT_NE(e.find("kick-off angle 30 deg puts the foot"), std::string::npos) << e;
  EXPECT_NE(e.find("above the surface"), std::string::npos) << e;
}

TEST(HopperDynamics, FreeFlightConservesEnergyAndMomentum) {
  // No gravity, no terrain, no stop damping: the released spring only moves energy between the spring and the
  // links, and no outside force acts, so the centre of mass keeps its (zero) velocity.
  RobotScenario sc = FreeFlightScenario();
  // Semi-implicit Euler with a configuration-dependent mass matrix conserves both only to first order in dt, so
  // the check is that the errors are small and halve with the step.
  double energy_error[2], momentum_error[2];
  const double dts[2] = {2e-6, 1e-6};
  double e0 = 0.0;
  for (int run = 0; run < 2; ++run) {
    sc.dt_s = dts[run];
    HopperDynamics robot(MakeHopperParams(sc));
    robot.Stand(-M_PI / 6);
    robot.Release(LegDrive::kSpring);
    e0 = robot.KineticEnergy() + robot.SpringEnergy() + robot.StopEnergy();
    double worst = 0.0, worst_v = 0.0;
    const int steps = static_cast<int>(0.05 / sc.dt_s);
    for (int i = 0; i < steps; ++i) {
      robot.Step();
      const double e = robot.KineticEnergy() + robot.SpringEnergy() + robot.StopEnergy();
      worst = std::max(worst, std::abs(e - e0));
      worst_v = std::max(worst_v, robot.Kinematics().v_W_com.norm());
    }
    std::printf("[ measure  ] free flight dt %.0e: energy error %.3g J of %.3g J, |v_com| <= %.3g m/s\n", sc.dt_s,
                worst, e0, worst_v);
    energy_error[run] = worst;
    momentum_error[run] = worst_v;
    // The leg went all the way out (it passes beta = 0.5 on the way to its extension stop).
    EXPECT_LT(robot.state().q[3], sc.stops.compression_angle_rad);
  }
  EXPECT_LT(energy_error[1], 5e-3 * e0);
  EXPECT_NEAR(energy_error[0] / energy_error[1], 2.0, 0.2);
  EXPECT_LT(momentum_error[1], 5e-3);
  EXPECT_NEAR(momentum_error[0] / momentum_error[1], 2.0, 0.2);
}

TEST(HopperDynamics, AStandingRobotReportsItsFootOnTheBedCarryingItsWeight) {
  // Before the first step too: a controller's first state after the release must not say the foot is in the air.
  RobotScenario sc = Scenario();
  HopperDynamics robot(MakeHopperParams(sc));
  robot.Stand(-M_PI / 6);
  EXPECT_TRUE(robot.contact().in_contact);
  EXPECT_EQ(robot.contact().segments_in_contact, sc.foot.segments);
  EXPECT_NEAR(robot.contact().n_N, robot.TotalMass() * sc.gravity_mps2, 1e-9 * robot.TotalMass());
  EXPECT_TRUE(SampleOf(robot, RobotPhase::kStanding).contact.in_contact);
}

TEST(HopperDynamics, LatchedRobotFallsFreely) {
  RobotScenario sc = Scenario();
  sc.terrain.spring.enabled = sc.terrain.plasticity.enabled = sc.terrain.damper.enabled = false;
  sc.terrain.inertial.enabled = sc.terrain.friction.enabled = false;
  HopperDynamics robot(MakeHopperParams(sc));
  robot.Stand(-M_PI / 6);
  const Vec2 c0 = robot.Kinematics().p_W_com;
  const int steps = 5000;
  for (int i = 0; i < steps; ++i) robot.Step();
  const Vec2 c = robot.Kinematics().p_W_com;
  // Semi-implicit Euler: z = -g dt^2 n (n + 1) / 2.
  EXPECT_NEAR(c.y() - c0.y(), -9.81 * robot.dt_s() * robot.dt_s() * steps * (steps + 1) / 2.0, 1e-12);
  EXPECT_NEAR(c.x(), c0.x(), 1e-12);
  EXPECT_NEAR(robot.state().q[3], robot.params().spring.WoundAngle(), 0.0);
}

TEST(HopperDynamics, ACompliantSoleStandsDeeperByItsPadWhileTheBedCarriesTheSameWeight) {
  // On a linear bed of stiffness k the standing robot sinks W / k; a pad of compliance c in series takes up c W more.
  // The first steps (before the robot starts to rock on its sole) must find the pad compressed by c W, carrying W.
  RobotScenario sc = Scenario();
  sc.terrain.plasticity.enabled = sc.terrain.inertial.enabled = false;
  sc.terrain.spring.stiffness_N_per_m = 2e4;
  RobotScenario padded = sc;
  padded.foot.pad_compliance_m_per_N = 1e-4;
  HopperDynamics rigid(MakeHopperParams(sc)), soft(MakeHopperParams(padded));
  rigid.Stand(-M_PI / 6);
  soft.Stand(-M_PI / 6);
  const double weight = soft.TotalMass() * sc.gravity_mps2;
  EXPECT_NEAR(rigid.state().q[1] - soft.state().q[1], 1e-4 * weight, 1e-12);
  const double z0 = soft.state().q[1];
  for (int i = 0; i < 10; ++i) soft.Step();
  EXPECT_NEAR(soft.state().q[1], z0, 1e-8);
  EXPECT_NEAR(soft.contact().n_N, weight, 1e-3 * weight);
  // The sole's deepest point is the pad's compression below the bed's surface under it.
  EXPECT_NEAR(soft.contact().max_depth_m, weight / 2e4 + 1e-4 * weight, 1e-7);
  padded.foot.pad_compliance_m_per_N = 0.1;
  EXPECT_NE(ErrorOf([&] { HopperDynamics d(MakeHopperParams(padded)); }).find("foot pad_compliance = 0.1"),
            std::string::npos);
}

TEST(HopperDynamics, RobotsOfDifferentFeetDoNotShareTheirKinematicsTable) {
  // Robots whose linkage solves alike share one table of the leg's kinematics; a foot 1 cm thicker must not be
  // handed the thinner one's: it stands 1 cm higher, its sole where the exact kinematics put it.
  HopperParams thin = MakeHopperParams(Scenario()), thick = thin;
  thick.model.p_F_sole_centre_m.y() -= 0.01;
  HopperDynamics a(thin), b(thick), c(thin);
  a.Stand(-M_PI / 6);
  b.Stand(-M_PI / 6);
  c.Stand(-M_PI / 6);
  EXPECT_NEAR(b.state().q[1] - a.state().q[1], 0.01, 1e-9);
  EXPECT_NEAR(b.Kinematics().p_W_sole_centre.y(), a.Kinematics().p_W_sole_centre.y(), 1e-9);
  EXPECT_EQ(c.state().q, a.state().q);  // the same robot again, from the shared table
}

TEST(LegSpring, HysteresisReturnsItsShareLessOfWhatTheSpringStores) {
  LegSpring spring;
  spring.hysteresis = 0.25;
  const double k = spring.stiffness_Nm_per_rad, b0 = 0.5, b1 = 1.0;
  // Loaded (the deflection growing) at the full stiffness, relaxing at 0.75 of it, far from the smoothing's rate.
  EXPECT_NEAR(spring.Torque(b1, 50.0), -k * b1, 1e-9 * k);
  EXPECT_NEAR(spring.Torque(b1, -50.0), -0.75 * k * b1, 1e-9 * k);
  // The same on the other side of rest (a deflection of the other sign growing is a load too).
  EXPECT_NEAR(spring.Torque(-b1, -50.0), k * b1, 1e-9 * k);
  EXPECT_NEAR(spring.Torque(-b1, 50.0), 0.75 * k * b1, 1e-9 * k);
  // A loading stroke from b0 to b1 and back stores k (b1^2 - b0^2) / 2 and returns 0.75 of it (trapezoid rule).
  double stored = 0.0, returned = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double b = b0 + (b1 - b0) * (i + 0.5) / n, db = (b1 - b0) / n;
    stored -= spring.Torque(b, 1.0 / n / 1e-6) * db;      // work done on the spring
    returned += spring.Torque(b, -1.0 / n / 1e-6) * -db;  // work the spring does
  }
  EXPECT_NEAR(stored, 0.5 * k * (b1 * b1 - b0 * b0), 1e-6);
  EXPECT_NEAR(returned / stored, 0.75, 1e-9);
  spring.hysteresis = 1.0;
  EXPECT_NE(ErrorOf([&] { spring.Validate(); }).find("spring hysteresis = 1 is out of range: expected [0, 0.95]"),
            std::string::npos)
      << ErrorOf([&] { spring.Validate(); });
}

TEST(LegSpring, OnAReleaseHysteresisIsAWeakerSpringWoundWithLess) {
  // Released once, never loaded again in stance: a spring of hysteresis h reads as one (1 - h) as stiff wound with
  // (1 - h) of the energy, to the take-off (the leg's bounce on its stop in flight loads it again: not compared).
  RobotScenario h = Scenario(), w = Scenario();
  h.spring.hysteresis = 0.2;
  w.spring.stiffness_Nm_per_rad *= 0.8;
  w.spring.stored_energy_J *= 0.8;
  HopperDynamics rh(MakeHopperParams(h)), rw(MakeHopperParams(w));
  rh.Stand(-M_PI / 6);
  rw.Stand(-M_PI / 6);
  rh.Release(LegDrive::kSpring);
  rw.Release(LegDrive::kSpring);
  HopperDynamics r0(MakeHopperParams(Scenario()));  // the spring without hysteresis
  r0.Stand(-M_PI / 6);
  r0.Release(LegDrive::kSpring);
  const Vec4 q0 = rh.state().q;
  for (int i = 0; i < 1000; ++i) rh.Step(), rw.Step(), r0.Step();  // 20 ms of the ~25 ms stance
  // Alike but for the smoothing at the release, where the opening's rate passes through zero: 0.05 % of the stroke,
  // against a difference of several per cent from the lossless spring.
  const double stroke = (rh.state().q - q0).norm();
  EXPECT_LT((rh.state().q - rw.state().q).norm(), 5e-4 * stroke);
  EXPECT_GT((rh.state().q - r0.state().q).norm(), 2e-2 * stroke);
  EXPECT_GT(rh.contact().n_N, 100.0);
}

TEST(HopperDynamics, TimeStepAboveTheContactLimitIsRefused) {
  RobotScenario sc = Scenario();
  sc.dt_s = 1e-3;
  const std::string e = ErrorOf([&] { HopperDynamics d(MakeHopperParams(sc)); });
  EXPECT_NE(e.find("robot time step dt = 0.001 s is out of range"), std::string::npos) << e;
}

TEST(Hop, SameHopTwiceIsBitIdentical) {
  const RobotScenario sc = Scenario();
  HopperDynamics a(MakeHopperParams(sc)), b(MakeHopperParams(sc));
  const HopResult ra = SimulateHop(a, sc.kick_angle_rad, LegDrive::kSpring, std::nullopt, sc.hop);
  const HopResult rb = SimulateHop(b, sc.kick_angle_rad, LegDrive::kSpring, std::nullopt, sc.hop);
  EXPECT_EQ(ra.efficiency, rb.efficiency);
  EXPECT_EQ(ra.landing_x_m, rb.landing_x_m);
  EXPECT_EQ(a.state().q, b.state().q);
}

TEST(Hop, TakesOffWithEnergyBalanceAndLandsAhead) {
  const RobotScenario sc = Scenario();
  HopperDynamics robot(MakeHopperParams(sc));
  const HopResult r = SimulateHop(robot, sc.kick_angle_rad, LegDrive::kSpring, std::nullopt, sc.hop);
  std::printf(
      "[ measure  ] 60 deg fixed mu: efficiency %.3f, slip %.1f mm, sinkage %.1f mm, take-off %.2f m/s at "
      "%.1f deg, peak foot force %.0f N, lands %.3f m ahead\n",
      r.efficiency, r.slip_m * 1e3, r.sinkage_m * 1e3, r.takeoff_velocity_mps.norm(), r.takeoff_angle_rad * 180 / M_PI,
      r.peak_foot_force_N, r.landing_x_m);
  ASSERT_TRUE(r.took_off);
  EXPECT_GT(r.efficiency, 0.0);
  EXPECT_LT(r.efficiency, 1.0);
  // Energy used: the spring's release down to the extension stop, less what is left at take-off.
  const LegSpring& s = robot.params().spring;
  EXPECT_LE(r.energy_used_J, s.stored_energy_J);
  EXPECT_GT(r.energy_used_J, s.stored_energy_J - s.Energy(robot.params().stops.extension_angle_rad) - 0.5);
  EXPECT_LE(r.total_kinetic_energy_J, r.energy_used_J);
  EXPECT_GE(r.total_kinetic_energy_J, r.kinetic_energy_J);
  EXPECT_GT(r.landing_x_m, 0.0);
  EXPECT_GT(r.takeoff_velocity_mps.x(), 0.0);
  // Ballistic figures agree with the take-off velocity.
  const double vz = r.takeoff_velocity_mps.y();
  EXPECT_NEAR(r.jump_height_m, vz * vz / (2 * 9.81), 1e-12);
}

// The flight turns the rigid robot at its take-off pitch rate: the pitch at touch-down is the take-off pitch plus
// rate x flight time, and only a pitch within 45 deg of level lands it on its foot.
TEST(Hop, LandingAttitudeIsTheTakeoffPitchTurnedOverTheFlight) {
  const RobotScenario sc = Scenario();
  int upright = 0, not_upright = 0;
  for (double deg : {50.0, 60.0, 70.0, 80.0, 90.0}) {
    HopperDynamics robot(MakeHopperParams(sc));
    Hop hop(robot, deg * M_PI / 180, LegDrive::kSpring, std::nullopt, sc.hop);
    while (!hop.Done()) {
      hop.Step();
      if (hop.phase() == RobotPhase::kLanded) break;
    }
    ASSERT_EQ(hop.phase(), RobotPhase::kLanded) << deg;
    const HopResult& r = hop.result();
    const HopSample at_flight = hop.FlightSample(hop.FlightStart());
    const double flight = hop.Touchdown() - hop.FlightStart();
    const double pitch0 = at_flight.k.body.angle_rad;
    std::printf(
        "[ measure  ] %2.0f deg kick: take-off pitch rate %+.2f rad/s, touch-down pitch %+.0f deg, %s, lands %.3f m "
        "ahead\n",
        deg, r.takeoff_pitch_rate_radps, r.touchdown_pitch_rad * 180 / M_PI,
        r.lands_upright ? "on its foot" : "NOT on its foot", r.landing_x_m);
    EXPECT_NEAR(r.touchdown_pitch_rad, std::remainder(pitch0 + at_flight.w_B_radps * flight, 2 * M_PI), 1e-9);
    EXPECT_LE(std::abs(r.touchdown_pitch_rad), M_PI);
    EXPECT_EQ(r.lands_upright, std::abs(r.touchdown_pitch_rad) <= kUprightPitchRad);
    (r.lands_upright ? upright : not_upright) += 1;
  }
  // The default 60 deg kick tumbles: it turns at several rad/s once the leg hits its stop.
  HopperDynamics robot(MakeHopperParams(sc));
  const HopResult r = SimulateHop(robot, sc.kick_angle_rad, LegDrive::kSpring, std::nullopt, sc.hop);
  EXPECT_GT(std::abs(r.takeoff_pitch_rate_radps), 2.0);
  EXPECT_FALSE(r.lands_upright);
  EXPECT_GT(not_upright, 0);
}

TEST(Hop, VariableFrictionAtSteepKicksSlipsMoreAndIsLessEfficient) {
  // The paper's Table III ordering: at 60 deg the DEM's mu (0.15-0.37) is below the material's 0.5, so the foot
  // slips more and less of the spring's energy reaches the body.
  RobotScenario sc = Scenario();
  sc.terrain.friction.mode = "fixed";
  HopperDynamics fixed(MakeHopperParams(sc));
  const HopResult rf = SimulateHop(fixed, sc.kick_angle_rad, LegDrive::kSpring, std::nullopt, sc.hop);
  sc.terrain.friction.mode = "table";
  HopperDynamics variable(MakeHopperParams(sc));
  const HopResult rv = SimulateHop(variable, sc.kick_angle_rad, LegDrive::kSpring, std::nullopt, sc.hop);
  std::printf("[ measure  ] efficiency fixed %.3f variable %.3f; slip fixed %.1f mm variable %.1f mm\n", rf.efficiency,
              rv.efficiency, rf.slip_m * 1e3, rv.slip_m * 1e3);
  EXPECT_LT(rv.efficiency, rf.efficiency);
  EXPECT_GT(std::abs(rv.slip_m), std::abs(rf.slip_m));
}

TEST(Hop, ForceProfileDriveDoesTheProfilesWork) {
  RobotScenario sc = Scenario();
  HopperDynamics robot(MakeHopperParams(sc));
  const auto profile = core::KickoffProfile::HalfSine(150.0, 0.05, sc.kick_angle_rad);
  const HopResult r = SimulateHop(robot, sc.kick_angle_rad, LegDrive::kForceProfile, profile, sc.hop);
  std::printf("[ measure  ] 150 N / 50 ms profile: work %.2f J, efficiency %.3f, take-off at %.1f ms\n",
              r.energy_used_J, r.efficiency, r.takeoff_time_s * 1e3);
  ASSERT_TRUE(r.took_off);
  EXPECT_GT(r.energy_used_J, 0.0);
  EXPECT_GT(r.efficiency, 0.0);
  EXPECT_LT(r.efficiency, 1.0);
}

TEST(HopperDynamics, CommandedLegForceWorkIsCountedAsEnergyUsed) {
  // As the free-flight test, plus a constant commanded force along the leg: the energy the links and springs gain
  // is the command's work (to first order in dt, as there), and DriveWork() counts it on top of the spring's.
  RobotScenario sc = FreeFlightScenario();
  double residual[2], work[2];
  const double dts[2] = {2e-6, 1e-6};
  for (int run = 0; run < 2; ++run) {
    sc.dt_s = dts[run];
    HopperDynamics robot(MakeHopperParams(sc));
    robot.Stand(-M_PI / 6);
    robot.Release(LegDrive::kSpring);
    robot.SetLegCommand(20.0);
    const double spring0 = robot.SpringEnergy();
    const double e0 = robot.KineticEnergy() + spring0 + robot.StopEnergy();
    // Up to just before the extension stop, where the stiff stop would add its own integration error.
    const double stop = robot.params().stops.extension_angle_rad;
    for (int i = 0; i < 200000 && robot.state().q[3] > stop + 0.02; ++i) robot.Step();
    ASSERT_LE(robot.state().q[3], stop + 0.02);
    const double e = robot.KineticEnergy() + robot.SpringEnergy() + robot.StopEnergy();
    work[run] = robot.DriveWork() - (spring0 - robot.SpringEnergy());
    residual[run] = e - e0 - work[run];
    std::printf("[ measure  ] 20 N leg command, dt %.0e: work %.4f J, energy gained %.4f J\n", sc.dt_s, work[run],
                e - e0);
    EXPECT_EQ(robot.LegCommand(), 20.0);
    if (run == 1) {
      const std::string err = ErrorOf([&] { robot.SetLegCommand(std::nan("")); });
      EXPECT_NE(err.find("leg command = nan N must be finite"), std::string::npos) << err;
      robot.Stand(-M_PI / 6);
      EXPECT_EQ(robot.LegCommand(), 0.0);  // a new hop starts without one
    }
  }
  EXPECT_GT(work[1], 1.0);
  EXPECT_LT(std::abs(residual[1]), 0.02 * work[1]);
  EXPECT_NEAR(residual[0] / residual[1], 2.0, 0.3);
}

TEST(HopperFrames, TreePosesSitOnTheUrdfJointsAndJointPositionsRebuildThem) {
  // What tf and joint_states publish must agree with the URDF: each link's origin in its parent is that joint's
  // origin, and turning the joints by JointPositions() from the body reproduces the solved poses.
  const RobotScenario sc = Scenario();
  const auto urdf = urdf::parseURDF(ReadFile(sc.ResolvedUrdfPath()));
  ASSERT_TRUE(urdf);
  HopperDynamics robot(MakeHopperParams(sc));
  Hop hop(robot, sc.kick_angle_rad, LegDrive::kSpring, std::nullopt, sc.hop);
  const HopperModel& model = robot.params().model;
  for (int steps : {0, 400, 800}) {  // standing, and twice during the stroke
    for (int i = 0; i < steps; ++i) hop.Step();
    const HopperKinematics k = robot.Kinematics();
    const auto rel = LegPosesInParents(k);
    const auto q = JointPositions(model, k);
    for (int i = 0; i < kNumLegLinks; ++i) {
      const auto joint = urdf->getJoint(model.names.joints[i]);
      ASSERT_TRUE(joint);
      const auto& o = joint->parent_to_joint_origin_transform.position;
      EXPECT_NEAR(rel[i].p_m.x(), o.x, 1e-9) << joint->name;
      EXPECT_NEAR(rel[i].p_m.y(), o.z, 1e-9) << joint->name;
      const std::optional<LegLink> parent = LegLinkParent(static_cast<LegLink>(i));
      const LinkPose2& X_WP = parent ? k.leg[static_cast<int>(*parent)] : k.body;
      const double angle = X_WP.angle_rad - joint->axis.y * q[i];
      EXPECT_NEAR(std::remainder(angle - k.leg[i].angle_rad, 2 * M_PI), 0.0, 1e-9) << joint->name;
      const Vec2 p = X_WP.p_m + Rotate(X_WP.angle_rad, Vec2(o.x, o.z));
      EXPECT_NEAR((p - k.leg[i].p_m).norm(), 0.0, 1e-9) << joint->name;
    }
  }
}

TEST(Imu, ReadsGravityStandingNothingInFreeFallAndTurnsWithTheBody) {
  HopSample a, b;
  b.t_s = a.t_s = 0.0;
  // Two samples at one instant: at rest, level: the specific force is +g up.
  EXPECT_LT((ImuBetween(a, b, 9.81).f_B_mps2 - Vec2(0.0, 9.81)).norm(), 1e-12);
  // Falling freely over 1 ms: nothing.
  b.t_s = 1e-3;
  a.v_WBo_mps = Vec2(0.3, 0.0);
  b.v_WBo_mps = Vec2(0.3, -9.81e-3);
  EXPECT_LT(ImuBetween(a, b, 9.81).f_B_mps2.norm(), 1e-9);
  // At rest pitched nose-up by 30 deg: gravity's reaction in the body's axes, forward component positive.
  a.v_WBo_mps = b.v_WBo_mps = Vec2::Zero();
  b.k.body.angle_rad = M_PI / 6;
  b.w_B_radps = 0.4;
  const ImuReading r = ImuBetween(a, b, 9.81);
  EXPECT_NEAR(r.f_B_mps2.x(), 9.81 * std::sin(M_PI / 6), 1e-12);
  EXPECT_NEAR(r.f_B_mps2.y(), 9.81 * std::cos(M_PI / 6), 1e-12);
  EXPECT_EQ(r.w_B_radps, 0.4);
  EXPECT_EQ(r.AsVector(), Eigen::Vector3d(r.f_B_mps2.x(), r.f_B_mps2.y(), 0.4));
}

TEST(Hop, FlightKinematicsCarriesTheSettledRobotAlongTheParabolaToTouchdown) {
  const RobotScenario sc = Scenario();
  HopperDynamics robot(MakeHopperParams(sc));
  Hop hop(robot, sc.kick_angle_rad, LegDrive::kSpring, std::nullopt, sc.hop);
  EXPECT_FALSE(hop.HasFlight());
  EXPECT_NE(ErrorOf([&] { hop.FlightKinematics(0.0); }).find("no ballistic flight"), std::string::npos);
  while (!hop.Done()) hop.Step();
  ASSERT_EQ(hop.phase(), RobotPhase::kLanded);
  ASSERT_TRUE(hop.HasFlight());
  const double t0 = hop.FlightStart(), t1 = hop.Touchdown();
  ASSERT_GT(t1, t0);
  EXPECT_NEAR(t1 - hop.result().takeoff_time_s, hop.result().flight_time_s, 1e-12);
  const HopperKinematics k_settled = robot.Kinematics();
  const HopperKinematics k0 = hop.FlightKinematics(t0);
  EXPECT_NEAR((k0.body.p_m - k_settled.body.p_m).norm(), 0.0, 1e-12);
  EXPECT_NEAR((k0.p_W_com - k_settled.p_W_com).norm(), 0.0, 1e-12);
  const double g = sc.gravity_mps2;
  for (double f : {0.25, 0.5, 1.0}) {
    const double t = t0 + f * (t1 - t0), tau = t - t0;
    const HopperKinematics k = hop.FlightKinematics(t);
    EXPECT_NEAR(k.p_W_com.y(), k0.p_W_com.y() + k0.v_W_com.y() * tau - 0.5 * g * tau * tau, 1e-12);
    // Rigid: the foot stays where it was relative to the body.
    EXPECT_NEAR((k.leg[static_cast<int>(LegLink::kFoot)].p_m - k.body.p_m).norm(),
                (k0.leg[static_cast<int>(LegLink::kFoot)].p_m - k0.body.p_m).norm(), 1e-12);
  }
  // At touch-down the lowest sole corner is on the initial surface.
  const HopperKinematics kt = hop.FlightKinematics(t1);
  const Vec2 half(0.5 * robot.params().model.sole_length_m, 0.0);
  const double lowest = std::min((kt.p_W_sole_centre + Rotate(kt.sole_angle_rad, half)).y(),
                                 (kt.p_W_sole_centre - Rotate(kt.sole_angle_rad, half)).y());
  EXPECT_NEAR(lowest, 0.0, 1e-9);
  // Clamped outside the flight.
  EXPECT_EQ(hop.FlightKinematics(t1 + 1.0).p_W_com, kt.p_W_com);
}

}  // namespace
}  // namespace granular_hopper::robot
