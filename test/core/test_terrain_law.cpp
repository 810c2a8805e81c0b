#include <gtest/gtest.h>

#include <cmath>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/rom/terrain_law.h"

namespace granular_hopper::rom {
namespace {

using core::DegToRad;
using core::InvalidArgument;

TEST(TerrainLaws, EachLawValidatesItsOwnCoefficients) {
  EXPECT_THROW(DepthSpring(0.0), InvalidArgument);
  EXPECT_THROW(DepthSpring(std::nan("")), InvalidArgument);
  EXPECT_THROW(PlasticUnloading(-1.0), InvalidArgument);
  EXPECT_THROW(ViscousDamper(-0.1), InvalidArgument);
  EXPECT_NO_THROW(ViscousDamper(0.0));
  EXPECT_THROW(InertialDrag(-1.0, 0.0), InvalidArgument);
  EXPECT_THROW(InertialDrag(1.0, -1.0), InvalidArgument);
  EXPECT_THROW(CoulombFriction::Fixed(2.5), InvalidArgument);
  try {
    DepthSpring(-5.0);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "DepthSpring stiffness = -5 N/m is out of range: expected (0, inf) N/m");
  }
}

TEST(TerrainLaws, SpringDamperAndInertialForces) {
  EXPECT_DOUBLE_EQ(DepthSpring(350.0).Force(0.02), 7.0);
  EXPECT_EQ(DepthSpring(350.0).Force(-0.01), 0.0);
  EXPECT_DOUBLE_EQ(ViscousDamper(2.0).Force(-0.5), -1.0);
  const InertialDrag drag(300.0, 800.0);
  EXPECT_DOUBLE_EQ(drag.Force(2.0, 0.05), (300.0 + 800.0 * 0.05) * 4.0);
  EXPECT_EQ(drag.Force(-2.0, 0.05), 0.0);  // moving out leaves a cavity
}

TEST(TerrainLaws, PlasticUnloadingLeavesACrater) {
  RomTerrainLaws laws;
  laws.spring = DepthSpring(1000.0);
  laws.plasticity = PlasticUnloading(1.0e5);
  RomTerrain t(laws);
  t.Update(0.05);  // deepest point 50 mm, carrying 50 N
  EXPECT_DOUBLE_EQ(t.Normal(0.05, 0.0).spring_N, 50.0);
  EXPECT_NEAR(t.Normal(0.0498, 0.0).spring_N, 50.0 - 1.0e5 * 0.0002, 1e-9);
  EXPECT_NEAR(t.SurfaceDepth(), 0.05 - 50.0 / 1.0e5, 1e-15);
  EXPECT_FALSE(t.Normal(0.0494, 0.0).in_contact);
  EXPECT_EQ(t.Normal(0.0494, 0.0).total_N, 0.0);
  EXPECT_DOUBLE_EQ(t.Normal(0.06, 0.0).spring_N, 60.0);  // virgin loading again below the crater
}

TEST(TerrainLaws, NormalForceNeverPulls) {
  RomTerrainLaws laws;
  laws.spring = DepthSpring(100.0);
  laws.damper = ViscousDamper(50.0);
  RomTerrain t(laws);
  const NormalForce f = t.Normal(0.01, -1.0);  // leaving fast: spring 1 N, damper -50 N
  EXPECT_TRUE(f.in_contact);
  EXPECT_EQ(f.total_N, 0.0);
  EXPECT_DOUBLE_EQ(f.damper_N, -50.0);
}

TEST(TerrainLaws, PlasticityNeedsASofterSpring) {
  RomTerrainLaws laws;
  laws.plasticity = PlasticUnloading(1.0e5);
  EXPECT_THROW(RomTerrain{laws}, InvalidArgument);
  laws.spring = DepthSpring(2.0e5);
  EXPECT_THROW(RomTerrain{laws}, InvalidArgument);
}

TEST(FrictionTable, InterpolatesLinearlyAndHoldsTheEnds) {
  const FrictionTable t({DegToRad(30.0), DegToRad(60.0)}, {0.37, 0.15});
  EXPECT_DOUBLE_EQ(t.Mu(DegToRad(30.0)), 0.37);
  EXPECT_NEAR(t.Mu(DegToRad(45.0)), 0.26, 1e-12);
  EXPECT_DOUBLE_EQ(t.Mu(DegToRad(10.0)), 0.37);
  EXPECT_DOUBLE_EQ(t.Mu(DegToRad(90.0)), 0.15);
  EXPECT_DOUBLE_EQ(CoulombFriction::Table(t).Mu(DegToRad(60.0)), 0.15);
}

TEST(FrictionTable, RejectsUnsortedOutOfRangeAndMismatchedTables) {
  EXPECT_THROW(FrictionTable({DegToRad(60.0), DegToRad(30.0)}, {0.1, 0.2}), InvalidArgument);
  EXPECT_THROW(FrictionTable({DegToRad(30.0), DegToRad(30.0)}, {0.1, 0.2}), InvalidArgument);
  EXPECT_THROW(FrictionTable({DegToRad(30.0)}, {2.1}), InvalidArgument);
  EXPECT_THROW(FrictionTable({DegToRad(30.0)}, {-0.1}), InvalidArgument);
  EXPECT_THROW(FrictionTable({DegToRad(95.0)}, {0.1}), InvalidArgument);
  EXPECT_THROW(FrictionTable({}, {}), InvalidArgument);
  EXPECT_THROW(FrictionTable({0.1, 0.2}, {0.1}), InvalidArgument);
  try {
    FrictionTable({DegToRad(60.0), DegToRad(30.0)}, {0.1, 0.2});
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("sorted"), std::string::npos) << e.what();
  }
}

TEST(RomTerrain, CriticalStepFollowsTheStiffestLaw) {
  RomTerrainLaws laws;
  laws.spring = DepthSpring(100.0);
  laws.plasticity = PlasticUnloading(4.0e6);
  const double m = 1.0;
  EXPECT_NEAR(RomTerrain(laws).CriticalTimeStep(m), 2.0 / std::sqrt(4.0e6), 1e-12);
  RomTerrainLaws damper_only;
  damper_only.damper = ViscousDamper(10.0);
  EXPECT_DOUBLE_EQ(RomTerrain(damper_only).CriticalTimeStep(m), 0.2);
  EXPECT_TRUE(std::isinf(RomTerrain(RomTerrainLaws{}).CriticalTimeStep(m)));
}

}  // namespace
}  // namespace granular_hopper::rom
