// The force-driven plate on the reduced-order terrain against closed forms and conservation laws.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/rom/rom_plate.h"

namespace granular_hopper::rom {
namespace {

using core::DegToRad;
constexpr double kHalfPi = 1.57079632679489661923;
constexpr double kG = 9.81;

PlateGeometry Plate(double mass) {
  PlateGeometry p;
  p.mass_kg = mass;
  return p;
}

// Katsuragi-Durian: m dv/dt = m g - (m/d1) v^2 - k z, so v^2(z) = a - (k d1/m) z + (v0^2 - a) exp(-2z/d1),
// a = g d1 + k d1^2 / (2m). Returns the largest |v^2 - closed form| relative to max(v0^2, a) while v > 0.
double KatsuragiDurianError(double dt, double v0) {
  const double m = 0.5, d1 = 0.02, k = 200.0;
  RomTerrainLaws laws;
  laws.spring = DepthSpring(k);
  laws.inertial = InertialDrag(m / d1, 0.0);
  RomPlate plate(Plate(m), RomTerrain(laws), dt, kG);
  plate.Reset(kHalfPi);
  plate.SetAxisVelocity(v0);
  const double a = kG * d1 + k * d1 * d1 / (2.0 * m);
  const double scale = std::max(v0 * v0, a);
  double worst = 0.0;
  for (int n = 0; n < 2000000; ++n) {
    plate.Step(0.0);
    const auto& s = plate.State();
    if (s.v_axis_mps <= 0.0) break;
    const double z = s.depth_m();
    const double exact = a - k * d1 / m * z + (v0 * v0 - a) * std::exp(-2.0 * z / d1);
    worst = std::max(worst, std::abs(s.v_axis_mps * s.v_axis_mps - exact) / scale);
  }
  return worst;
}

TEST(RomPlateAnalytic, FollowsKatsuraginDurianClosedFormToPointOnePercent) {
  const double impact = KatsuragiDurianError(1e-6, 1.5);  // impact at 1.5 m/s
  const double rest = KatsuragiDurianError(1e-6, 0.0);    // released at rest on the surface
  std::printf("[ measure  ] Katsuragi-Durian max relative v^2 error: %.3g (impact), %.3g (from rest)\n", impact, rest);
  EXPECT_LT(impact, 1e-3);
  EXPECT_LT(rest, 1e-3);
}

TEST(RomPlateAnalytic, ErrorIsFirstOrderInTheStep) {
  const double e1 = KatsuragiDurianError(4e-6, 1.5);
  const double e2 = KatsuragiDurianError(2e-6, 1.5);
  EXPECT_GT(e1 / e2, 1.7);
  EXPECT_LT(e1 / e2, 2.3);
}

TEST(RomPlateAnalytic, StaticSinkageUnderConstantForce) {
  const double m = 0.585, k = 2000.0, f0 = 100.0;
  for (bool plastic : {false, true}) {
    RomTerrainLaws laws;
    laws.spring = DepthSpring(k);
    laws.damper = ViscousDamper(200.0);  // overdamped: the load never reverses
    if (plastic) laws.plasticity = PlasticUnloading(1e6);
    RomPlate plate(Plate(m), RomTerrain(laws), 1e-5, kG);
    plate.Reset(kHalfPi);
    for (int n = 0; n < 300000; ++n) plate.Step(f0);
    EXPECT_NEAR(plate.State().depth_m(), (f0 + m * kG) / k, 1e-9) << "plastic " << plastic;
    EXPECT_NEAR(plate.State().n_bottom_N, f0 + m * kG, 1e-6);
    EXPECT_NEAR(plate.State().v_axis_mps, 0.0, 1e-9);
  }
}

TEST(RomPlateAnalytic, AddedMassConservesTheMomentumOfPlateAndCoMovingGrains) {
  // Only the added-mass law, no gravity: d((m + k z) v)/dt = F, so m z + k z^2 / 2 = F t^2 / 2.
  const double m = 0.585, k = 10.0, f0 = 50.0, dt = 1e-6;
  RomTerrainLaws laws;
  laws.added_mass = AddedMass(k);
  RomPlate plate(Plate(m), RomTerrain(laws), dt, 0.0);
  plate.Reset(kHalfPi);
  const int steps = 100000;
  for (int n = 0; n < steps; ++n) plate.Step(f0);
  const double t = steps * dt;
  const double z = (-m + std::sqrt(m * m + k * f0 * t * t)) / k;
  const double z_free = f0 * t * t / (2.0 * m);
  std::printf("[ measure  ] added mass: depth %.6f m (closed form %.6f, without the law %.6f), mass %.4f kg\n",
              plate.State().depth_m(), z, z_free, plate.State().added_mass_kg);
  EXPECT_NEAR(plate.State().depth_m(), z, 1e-4 * z);
  EXPECT_NEAR(plate.State().added_mass_kg, k * z, 1e-4 * k * z);
  // The bed's force on the plate is the co-moving grains' reaction: F - m dv/dt.
  EXPECT_NEAR((m + k * z) * plate.State().v_axis_mps, f0 * t, 1e-3 * f0 * t);
  EXPECT_GT(plate.State().F_Po_W_N.z(), 0.0);
}

TEST(RomTerrainLaw, AddedMassRefusesANegativeMassPerDepth) {
  try {
    AddedMass bad(-1.0);
    FAIL() << "accepted";
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("mass_per_depth"), std::string::npos) << e.what();
  }
}

struct EnergyBudget {
  double drive = 0.0, gravity = 0.0, stored = 0.0, dissipated = 0.0;
  double Residual() const { return std::abs(drive + gravity - stored - dissipated); }
};

EnergyBudget SpringDamperBudget(double dt) {
  const double m = 0.585, k = 3000.0, c = 5.0;
  RomTerrainLaws laws;
  laws.spring = DepthSpring(k);
  laws.damper = ViscousDamper(c);
  RomPlate plate(Plate(m), RomTerrain(laws), dt, kG);
  plate.Reset(kHalfPi);
  const auto profile = core::KickoffProfile::HalfSine(50.0, 0.1, kHalfPi);
  EnergyBudget e;
  const int steps = static_cast<int>(std::lround(0.3 / dt));
  for (int n = 0; n < steps; ++n) {
    const double z0 = plate.State().depth_m();
    const double f = profile.Force(n * dt);
    plate.Step(f);
    const double dz = plate.State().depth_m() - z0;
    e.drive += f * dz;
    e.gravity += m * kG * dz;
    // What the bed pushed beyond the elastic spring went into the damper.
    e.dissipated += (plate.State().n_bottom_N - k * std::max(z0, 0.0)) * dz;
  }
  const double z = plate.State().depth_m(), v = plate.State().v_axis_mps;
  e.stored = 0.5 * m * v * v + 0.5 * k * z * z;
  return e;
}

TEST(RomPlateConservation, SpringDamperEnergyBalanceWithinIntegrationError) {
  const EnergyBudget e = SpringDamperBudget(1e-5);
  std::printf("[ measure  ] energy: drive %.4f J, gravity %.4f J, stored %.4f J, damper %.4f J, residual %.2e J\n",
              e.drive, e.gravity, e.stored, e.dissipated, e.Residual());
  ASSERT_GT(e.drive, 0.1);
  ASSERT_GT(e.dissipated, 0.1 * e.drive);  // the damper really took a share
  EXPECT_LT(e.Residual(), 1e-3 * e.drive);
  // The residual is the integrator's: it shrinks in proportion to the step.
  const double ratio = e.Residual() / SpringDamperBudget(0.5e-5).Residual();
  EXPECT_GT(ratio, 1.7);
  EXPECT_LT(ratio, 2.3);
}

TEST(RomPlateFriction, SlidingPlateCarriesMuTimesNormal) {
  RomTerrainLaws laws;
  laws.spring = DepthSpring(350.0);
  laws.inertial = InertialDrag(300.0, 800.0);
  laws.friction = CoulombFriction::Fixed(0.5);
  RomPlate plate(Plate(0.585), RomTerrain(laws), 1e-5, kG);
  const double angle = DegToRad(60.0);
  plate.Reset(angle);
  const auto profile = core::PaperProfile(angle);
  for (int n = 0; n < 5000; ++n) plate.Step(profile.Force(n * 1e-5));
  const auto& s = plate.State();
  ASSERT_GT(s.v_axis_mps, 0.1);
  EXPECT_NEAR(s.f_friction_N / s.n_bottom_N, 0.5, 1e-12);
  EXPECT_LT(s.face(core::PlateFace::kBottom).tangential_W.x(), 0.0);  // opposes the forward slide
  EXPECT_NEAR(s.p_WPo_m.x(), s.s_axis_m * std::cos(angle), 1e-15);
  EXPECT_NEAR(s.depth_m(), s.s_axis_m * std::sin(angle), 1e-15);
}

TEST(RomPlateRange, APlateDrivenOutOfThePhysicalRangeStopsWithAClearMessage) {
  // No terrain law: 10 kN on 0.585 kg passes 100 m/s within 6 ms, and the step says so instead of running on.
  RomPlate plate(Plate(0.585), RomTerrain(RomTerrainLaws{}), 1e-5, kG);
  plate.Reset(DegToRad(90.0));
  try {
    for (int n = 0; n < 100000; ++n) plate.Step(core::kMaxKickForceN);
    FAIL() << "ran 1 s of a 10 kN push on a free plate";
  } catch (const core::SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("left the physical range"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("100 m/s"), std::string::npos) << e.what();
  }
}

TEST(RomPlateFriction, StaticFrictionHoldsThePlateWhenThePushDrops) {
  RomTerrainLaws laws;
  laws.spring = DepthSpring(2000.0);
  laws.damper = ViscousDamper(100.0);
  laws.friction = CoulombFriction::Fixed(2.0);
  RomPlate plate(Plate(0.585), RomTerrain(laws), 1e-5, kG);
  plate.Reset(DegToRad(30.0));
  for (int n = 0; n < 20000; ++n) plate.Step(50.0);
  const double s_pushed = plate.State().s_axis_m;
  // The spring now pushes the plate back up the axis; friction (cap 2 N) holds it, exactly.
  for (int n = 0; n < 20000; ++n) plate.Step(5.0);
  const auto& s = plate.State();
  EXPECT_EQ(s.v_axis_mps, 0.0);
  EXPECT_NEAR(s.s_axis_m, s_pushed, 1e-4);
  EXPECT_GT(s.n_bottom_N, 0.0);
  EXPECT_LT(s.f_friction_N, 2.0 * s.n_bottom_N);                      // static friction below its cap
  EXPECT_GT(s.face(core::PlateFace::kBottom).tangential_W.x(), 0.0);  // and pointing forward, against the spring
}

TEST(RomPlatePlasticity, UnloadingLeavesACraterWhereAnElasticBedThrowsThePlateOut) {
  auto run = [](bool plastic) {
    RomTerrainLaws laws;
    laws.spring = DepthSpring(2000.0);
    laws.damper = ViscousDamper(20.0);
    if (plastic) laws.plasticity = PlasticUnloading(1e6);
    RomPlate plate(Plate(0.585), RomTerrain(laws), 1e-5, kG);
    plate.Reset(kHalfPi);
    const auto profile = core::KickoffProfile::HalfSine(200.0, 0.1, kHalfPi);
    double deepest = 0.0, shallowest_after = 1.0;
    for (int n = 0; n < 40000; ++n) {
      plate.Step(profile.Force(n * 1e-5));
      deepest = std::max(deepest, plate.State().depth_m());
      if (n * 1e-5 > 0.1) shallowest_after = std::min(shallowest_after, plate.State().depth_m());
    }
    return std::make_pair(deepest, shallowest_after);
  };
  const auto [deep_p, after_p] = run(true);
  const auto [deep_e, after_e] = run(false);
  ASSERT_GT(deep_p, 0.05);
  // Rebound only through the stiff branch: a sudden release of F_peak = k z_max lifts at most 2 F_peak / k_u.
  EXPECT_GT(after_p, deep_p - 2.0 * 2000.0 * deep_p / 1e6);
  EXPECT_LT(after_e, 0.0);  // the elastic spring's stored energy launches the plate out of the bed
}

TEST(RomPlate, RefusesATimeStepAboveTheStableLimit) {
  RomTerrainLaws laws;
  laws.spring = DepthSpring(350.0);
  laws.plasticity = PlasticUnloading(2e6);
  try {
    RomPlate(Plate(0.585), RomTerrain(laws), 1e-3, kG);
    FAIL() << "accepted an unstable dt";
  } catch (const core::InvalidArgument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("dt = 0.001 s"), std::string::npos) << m;
    EXPECT_NE(m.find("critical step"), std::string::npos) << m;
  }
  EXPECT_THROW(RomPlate(Plate(-1.0), RomTerrain(laws), 1e-5, kG), core::InvalidArgument);
  EXPECT_THROW(RomPlate(Plate(0.585), RomTerrain(laws), 1e-5, -9.81), core::InvalidArgument);
}

TEST(RomPlate, NonFiniteDriveStopsWithTheStepNamed) {
  RomPlate plate(Plate(0.585), RomTerrain(RomTerrainLaws{}), 1e-5, kG);
  plate.Reset(kHalfPi);
  plate.Step(1.0);
  try {
    plate.Step(std::nan(""));
    FAIL();
  } catch (const core::SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("step 1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace granular_hopper::rom
