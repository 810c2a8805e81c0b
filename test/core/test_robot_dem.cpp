// The robot's foot on the DEM bed: the box-sphere contact of a turned box, the bed's wrench on a kinematic foot,
// and the coupled robot (momentum, static support, tilt, determinism). On test/config/robot_dem_tiny.yaml's bed
// (~800 grains of 5 mm), prepared once for the whole file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/dem/dem_foot.h"
#include "granular_hopper/robot/hop.h"
#include "granular_hopper/robot_scenario.h"

namespace granular_hopper {
namespace {

using dem::Vec3;
using robot::FootMotion;
using robot::Vec2;

const std::string kSource = GRANULAR_HOPPER_SOURCE_DIR;

RobotScenario TinyScenario() { return LoadRobotScenarioFile(kSource + "/test/config/robot_dem_tiny.yaml"); }

// ---- box-sphere contact ----

TEST(BoxSphereContact, AnUnturnedBoxMatchesTheAxisAlignedCase) {
  const Vec3 c(0.0, 0.0, 0.0), h(0.075, 0.025, 0.005);
  dem::BoxSphereHit hit;
  // A sphere of r = 1 mm whose centre is 0.8 mm below the bottom face: overlap 0.2 mm, pushed down.
  ASSERT_TRUE(dem::BoxSphereContact(c, h, 1.0, 0.0, Vec3(0.01, 0.0, -0.0058), 0.001, &hit));
  EXPECT_NEAR(hit.delta, 0.0002, 1e-12);
  EXPECT_NEAR((hit.normal - Vec3(0, 0, -1)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((hit.arm - Vec3(0.01, 0.0, -0.005)).norm(), 0.0, 1e-12);
  EXPECT_EQ(hit.face, 0);
  EXPECT_FALSE(dem::BoxSphereContact(c, h, 1.0, 0.0, Vec3(0.01, 0.0, -0.0061), 0.001, &hit));
  // Beside the end face (+x): the front face.
  ASSERT_TRUE(dem::BoxSphereContact(c, h, 1.0, 0.0, Vec3(0.0755, 0.0, 0.0), 0.001, &hit));
  EXPECT_EQ(hit.face, 2);
  EXPECT_NEAR(hit.delta, 0.0005, 1e-12);
}

TEST(BoxSphereContact, ATurnedBoxTurnsTheNormalTheArmAndTheFaces) {
  const Vec3 c(0.1, 0.0, 0.2), h(0.075, 0.025, 0.005);
  const double pitch = 0.3, cp = std::cos(pitch), sp = std::sin(pitch);
  auto to_world = [&](const Vec3& v) { return Vec3(cp * v.x() - sp * v.z(), v.y(), sp * v.x() + cp * v.z()); };
  // A point 0.8 mm below the bottom face in the box frame, 40 mm towards the front.
  const Vec3 x = c + to_world(Vec3(0.04, 0.01, -0.0058));
  dem::BoxSphereHit hit;
  ASSERT_TRUE(dem::BoxSphereContact(c, h, cp, sp, x, 0.001, &hit));
  EXPECT_NEAR(hit.delta, 0.0002, 1e-12);
  EXPECT_NEAR((hit.normal - to_world(Vec3(0, 0, -1))).norm(), 0.0, 1e-12);
  EXPECT_NEAR((hit.arm - to_world(Vec3(0.04, 0.01, -0.005))).norm(), 0.0, 1e-12);
  EXPECT_EQ(hit.face, 0);
  // The same world point against the unturned box misses it (it lies 12 mm off the bottom face's plane there).
  EXPECT_FALSE(dem::BoxSphereContact(c, h, 1.0, 0.0, x, 0.001, &hit));
}

TEST(BoxSphereContact, ACentreInsideTheBoxLeavesByTheNearestFace) {
  const Vec3 c = Vec3::Zero(), h(0.075, 0.025, 0.005);
  dem::BoxSphereHit hit;
  // 1 mm inside the top face (z = +5 mm), far from the others.
  ASSERT_TRUE(dem::BoxSphereContact(c, h, 1.0, 0.0, Vec3(0.0, 0.0, 0.004), 0.002, &hit));
  EXPECT_EQ(hit.face, 1);
  EXPECT_NEAR((hit.normal - Vec3(0, 0, 1)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(hit.delta, 0.003, 1e-12);  // radius plus the depth inside
}

TEST(DemPlateConfig, ABoxShorterThanThePlateIsNamedAsSuch) {
  // Not as a start position out of an inverted range.
  dem::DemPlateConfig c;
  c.bed.box_size_m = Vec3(0.10, 0.15, 0.20);
  try {
    c.Validate();
    FAIL() << "a 150 mm plate was accepted in a 100 mm box";
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("does not fit in the bed box 0.1 x 0.15 m"), std::string::npos) << e.what();
  }
}

// ---- the bed's wrench on a kinematic foot ----

class DemFootTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scenario_ = new RobotScenario(TinyScenario());
    robot::HopperParams p = MakeHopperParams(*scenario_);
    bed_ = MakeFootBed(*scenario_, p.model).release();
  }
  static void TearDownTestSuite() {
    delete bed_;
    delete scenario_;
  }
  static RobotScenario* scenario_;
  static robot::FootBed* bed_;
};
RobotScenario* DemFootTest::scenario_ = nullptr;
robot::FootBed* DemFootTest::bed_ = nullptr;

TEST_F(DemFootTest, AFootLandingPitchedGetsAMomentThatLevelsIt) {
  // The foot turned by +-8 deg comes down at 0.1 m/s with its low end just above the surface, until the grains
  // carry 20 N: the low end digs in first, so their moment about the sole centre turns the foot back to level.
  for (const double pitch : {0.14, -0.14}) {
    std::unique_ptr<robot::FootBed> bed = bed_->Clone();
    FootMotion m;
    bed->Reset(m);
    const double half_length = 0.5 * 0.150;
    m.angle_rad = pitch;
    m.p_WSo = Vec2(0.0, half_length * std::sin(std::abs(pitch)) + 0.002);
    m.v_WSo = Vec2(0.0, -0.1);
    const double dt = bed->TimeStep();
    int k = 0;
    for (; k < 100000 && bed->Load().F_So_W.y() < 20.0; ++k) {
      m.p_WSo.y() += m.v_WSo.y() * dt;
      bed->Advance(m);
    }
    const robot::FootLoad& load = bed->Load();
    ASSERT_GE(load.F_So_W.y(), 20.0) << "the foot never met the bed (pitch " << pitch << ")";
    EXPECT_LT(load.M_So_Nm * pitch, 0.0) << "pitch " << pitch << " rad, moment " << load.M_So_Nm << " N m";
    // The grains under the low end carry it: the moment is the force at most half a sole length from So.
    EXPECT_GT(std::abs(load.M_So_Nm), 0.25 * half_length * load.F_So_W.y()) << pitch;
    EXPECT_LE(std::abs(load.M_So_Nm), 1.05 * half_length * load.F_So_W.norm()) << pitch;
  }
}

TEST_F(DemFootTest, AFootFarAboveTheBedFeelsNothing) {
  std::unique_ptr<robot::FootBed> bed = bed_->Clone();
  FootMotion m;
  bed->Reset(m);
  m.p_WSo = Vec2(0.0, 0.05);
  bed->Advance(m);
  EXPECT_EQ(bed->Load().contacts, 0);
  EXPECT_EQ(bed->Load().F_So_W.norm(), 0.0);
}

TEST_F(DemFootTest, ANonFiniteFootPoseIsRefusedWithTheStep) {
  std::unique_ptr<robot::FootBed> bed = bed_->Clone();
  FootMotion m;
  bed->Reset(m);
  m.v_WSo.x() = std::nan("");
  try {
    bed->Advance(m);
    FAIL() << "a NaN foot velocity was accepted";
  } catch (const core::SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("not finite"), std::string::npos) << e.what();
  }
}

// ---- the coupled robot ----

class RobotOnDemTest : public DemFootTest {
 protected:
  std::unique_ptr<robot::HopperDynamics> Robot() const {
    return std::make_unique<robot::HopperDynamics>(MakeHopperParams(*scenario_), bed_->Clone());
  }
};

TEST_F(RobotOnDemTest, TheStandingRobotSettlesWithTheFootCarryingItsWeight) {
  auto robot = Robot();
  robot->Stand(core::DegToRad(60.0) - M_PI / 2);
  const double weight = robot->TotalMass() * scenario_->gravity_mps2;
  EXPECT_NEAR(robot->contact().n_N / weight, 1.0, 0.01) << "after " << robot->settle_time_s() << " s of settling";
  EXPECT_LT(std::abs(robot->contact().f_friction_N), 0.01 * weight);
  EXPECT_LT(robot->settle_time_s(), robot->bed()->SettleTimeMax()) << "it did not come to rest";
  // The sole has sunk into the bed, and the robot stands (nearly) level.
  EXPECT_LT(robot->Kinematics().p_W_sole_centre.y(), 0.0);
  EXPECT_LT(std::abs(robot->state().q[2]), 0.1);
}

TEST_F(RobotOnDemTest, TheGrainsImpulseOnTheFootIsTheRobotsMomentumChange) {
  // The latched robot, standing level, lifted 2 mm and dropped flat onto the bed: through the fall and the impact,
  // sum (F_bed + M g) dt = M dv_com along x and z. The bed's force enters through the foot's Jacobian, so this
  // checks that the coupling hands the robot the grains' whole impulse.
  auto robot = Robot();
  robot->Stand(core::DegToRad(90.0) - M_PI / 2);
  robot::HopperState lifted = robot->state();
  lifted.q[1] += 0.002;
  robot->SetState(lifted);
  const double M = robot->TotalMass(), g = scenario_->gravity_mps2, dt = robot->dt_s();
  const Vec2 v0 = robot->Kinematics().v_W_com;
  Vec2 impulse = Vec2::Zero();
  double peak_N = 0.0;
  const int steps = static_cast<int>(std::lround(0.05 / dt));  // 20 ms of fall, then the impact and rebound
  for (int k = 0; k < steps; ++k) {
    const Vec2 f = robot->bed()->Load().F_So_W;  // the load this step integrates
    impulse += (f + Vec2(0.0, -M * g)) * dt;
    peak_N = std::max(peak_N, f.norm());
    robot->Step();
  }
  const Vec2 dp = M * (robot->Kinematics().v_W_com - v0);
  const double p_impact = M * std::sqrt(2.0 * g * 0.002);
  EXPECT_GT(peak_N, 2.0 * M * g) << "the drop never hit the bed";
  EXPECT_NEAR(impulse.x(), dp.x(), 2e-3 * p_impact);
  EXPECT_NEAR(impulse.y(), dp.y(), 2e-3 * p_impact);
}

TEST_F(RobotOnDemTest, AHopRepeatsBitForBit) {
  auto a = Robot();
  auto b = Robot();
  const double angle = core::DegToRad(60.0);
  const robot::HopResult ra = robot::SimulateHop(*a, angle, robot::LegDrive::kSpring);
  const robot::HopResult rb = robot::SimulateHop(*b, angle, robot::LegDrive::kSpring);
  // Standing again at the same angle starts from the settled robot and bed kept from the first stand.
  const robot::HopResult ra2 = robot::SimulateHop(*a, angle, robot::LegDrive::kSpring);
  EXPECT_TRUE(ra.took_off);
  for (const robot::HopResult* r : {&rb, &ra2}) {
    EXPECT_EQ(ra.efficiency, r->efficiency);
    EXPECT_EQ(ra.takeoff_time_s, r->takeoff_time_s);
    EXPECT_EQ(ra.takeoff_velocity_mps, r->takeoff_velocity_mps);
    EXPECT_EQ(ra.slip_m, r->slip_m);
    EXPECT_EQ(ra.sinkage_m, r->sinkage_m);
    EXPECT_EQ(ra.peak_foot_force_N, r->peak_foot_force_N);
  }
}

}  // namespace
}  // namespace granular_hopper
