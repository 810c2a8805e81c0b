// DEM contact laws and integrator against analytic single- and two-body results.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/dem/dem_world.h"

namespace granular_hopper::dem {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kE = 1.0e9, kNu = 0.3, kRho = 2500.0;

ContactModel Model(double e, double mu, std::optional<SdsRolling> rolling = std::nullopt) {
  return ContactModel(HertzNormal(kE, kNu), RestitutionDamping(e), MindlinTangential(mu, 1.0), rolling);
}

// One sphere of radius r above the floor of a large box.
DemWorld SphereOverFloor(double r, double z, const ContactModel& wall, double dt, const Vec3& gravity) {
  Particles p;
  p.Add(Vec3(0.5, 0.5, z), r, kRho);
  Container box;
  box.lo = Vec3::Zero();
  box.hi = Vec3(1.0, 1.0, 1.0);
  DemSettings s;
  s.dt_s = dt;
  s.gravity = gravity;
  return DemWorld(std::move(p), box, wall, wall, s);
}

struct Impact {
  double peak_force = 0.0, contact_time = 0.0, exit_speed = 0.0;
};

// Head-on impact on the floor at speed v0, no gravity.
Impact ImpactOnFloor(double e, double v0, double r, double dt) {
  DemWorld w = SphereOverFloor(r, r * 1.001, Model(e, 0.0), dt, Vec3::Zero());
  w.mutable_particles().v[0] = Vec3(0.0, 0.0, -v0);
  Impact out;
  int in_contact = 0;
  bool touched = false;
  for (int s = 0; s < 10000000; ++s) {
    w.Step();
    const double gap = w.particles().x[0].z() - r;
    if (gap < 0.0) {
      touched = true;
      ++in_contact;
      out.peak_force = std::max(out.peak_force, w.forces()[0].z());
    } else if (touched) {
      break;
    }
  }
  out.contact_time = in_contact * dt;
  out.exit_speed = w.particles().v[0].z();
  return out;
}

TEST(DemLaws, EachPieceValidatesItsCoefficients) {
  EXPECT_THROW(HertzNormal(-1.0, 0.3), core::InvalidArgument);
  EXPECT_THROW(HertzNormal(1e9, 0.5), core::InvalidArgument);
  EXPECT_THROW(RestitutionDamping(0.0), core::InvalidArgument);
  EXPECT_THROW(RestitutionDamping(1.2), core::InvalidArgument);
  EXPECT_THROW(MindlinTangential(-0.1, 1.0), core::InvalidArgument);
  EXPECT_THROW(SdsRolling(0.0, 1.0, 0.15), core::InvalidArgument);
  EXPECT_THROW(SdsRolling(5000.0, -1.0, 0.15), core::InvalidArgument);
  try {
    MindlinTangential(std::nan(""), 1.0);
    FAIL();
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("MindlinTangential friction = nan"), std::string::npos) << e.what();
  }
}

TEST(DemLaws, RestitutionDampingInvertsItsOwnCollision) {
  EXPECT_EQ(RestitutionDamping::AlphaForRestitution(1.0), 0.0);
  for (double e : {0.2, 0.5, 0.9}) {
    EXPECT_NEAR(RestitutionDamping::RestitutionForAlpha(RestitutionDamping::AlphaForRestitution(e)), e, 1e-6);
  }
  // Tsuji's polynomial fit, which LAMMPS' `damping tsuji` uses, gives alpha = 0.5986 for e = 0.5: a few per cent
  // more damping than the exact inversion, i.e. a slightly lower restitution.
  const double lammps_e = RestitutionDamping::RestitutionForAlpha(0.5986);
  std::printf("[ measure  ] alpha(0.5) = %.4f; LAMMPS' alpha 0.5986 gives e = %.4f\n",
              RestitutionDamping::AlphaForRestitution(0.5), lammps_e);
  EXPECT_NEAR(lammps_e, 0.5, 0.03);
  EXPECT_LT(lammps_e, 0.5);
}

TEST(DemHertz, PeakForceAndContactTimeMatchHertzTheory) {
  const double r = 1e-3, v0 = 1.0;
  const double m = kRho * 4.0 / 3.0 * kPi * r * r * r;
  const double e_star = kE / (2.0 * (1.0 - kNu * kNu));
  // Sphere on a rigid-but-equally-elastic plane: R* = r, m* = m (LAMMPS' wall convention).
  const double k = 4.0 / 3.0 * e_star * std::sqrt(r);
  const double d0 = std::pow(m * v0 * v0 / k, 0.4);
  const double d_max = std::pow(1.25, 0.4) * d0;
  const double f_max = k * std::pow(d_max, 1.5);
  // t_c = 2 d_max / v0 * int_0^1 (1 - u^2.5)^-1/2 du, the integral being (2/5) B(2/5, 1/2).
  const double t_c = 2.0 * d_max / v0 * 0.4 * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
  const Impact hit = ImpactOnFloor(1.0, v0, r, t_c / 4000.0);
  std::printf("[ measure  ] Hertz: peak %.4f N (theory %.4f), contact %.4g s (theory %.4g), exit %.5f m/s\n",
              hit.peak_force, f_max, hit.contact_time, t_c, hit.exit_speed);
  EXPECT_NEAR(hit.peak_force / f_max, 1.0, 0.02);
  EXPECT_NEAR(hit.contact_time / t_c, 1.0, 0.02);
  EXPECT_NEAR(hit.exit_speed, v0, 1e-3 * v0);  // no damping: elastic
}

// Two equal grains head on (the batched grain-grain kernel): R* = r/2, m* = m/2, relative speed v0.
TEST(DemHertz, TwoGrainsCollideAsHertzTheorySays) {
  const double r = 1e-3, v0 = 1.0;
  const double m = kRho * 4.0 / 3.0 * kPi * r * r * r;
  const double e_star = kE / (2.0 * (1.0 - kNu * kNu));
  const double r_eff = 0.5 * r, m_eff = 0.5 * m;
  const double k = 4.0 / 3.0 * e_star * std::sqrt(r_eff);
  const double d_max = std::pow(1.25 * m_eff * v0 * v0 / k, 0.4);
  const double f_max = k * std::pow(d_max, 1.5);
  const double t_c = 2.0 * d_max / v0 * 0.4 * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
  for (double e : {1.0, 0.5}) {
    Particles p;
    p.Add(Vec3(0.5 - 1.0005 * r, 0.5, 0.5), r, kRho);
    p.Add(Vec3(0.5 + 1.0005 * r, 0.5, 0.5), r, kRho);
    p.v[0] = Vec3(0.5 * v0, 0.0, 0.0);
    p.v[1] = Vec3(-0.5 * v0, 0.0, 0.0);
    Container box;
    DemSettings s;
    s.dt_s = t_c / 4000.0;
    s.gravity = Vec3::Zero();
    DemWorld w(std::move(p), box, Model(e, 0.3), Model(e, 0.3), s);
    double peak = 0.0;
    int in_contact = 0;
    bool touched = false;
    for (int step = 0; step < 100000; ++step) {
      w.Step();
      const double gap = w.particles().x[1].x() - w.particles().x[0].x() - 2.0 * r;
      if (gap < 0.0) {
        touched = true;
        ++in_contact;
        peak = std::max(peak, -w.forces()[0].x());
        EXPECT_EQ(w.forces()[0].x(), -w.forces()[1].x());  // action and reaction
      } else if (touched) {
        break;
      }
    }
    const double exit = w.particles().v[1].x() - w.particles().v[0].x();
    std::printf("[ measure  ] two grains e=%.1f: peak %.4f N (theory %.4f), contact %.4g s (theory %.4g), e %.4f\n", e,
                peak, f_max, in_contact * s.dt_s, t_c, exit / v0);
    EXPECT_NEAR(exit / v0, e, 0.02 * e);
    if (e == 1.0) {
      EXPECT_NEAR(peak / f_max, 1.0, 0.02);
      EXPECT_NEAR(in_contact * s.dt_s / t_c, 1.0, 0.02);
    }
  }
}

// The batched grain-grain kernel applies the same law as the single-contact one: an oblique, spinning, sliding
// pair (friction and rolling caps both active), force and torques on both grains, over several steps of history.
TEST(DemLaws, BatchedGrainPairsMatchTheSingleContactLaw) {
  const double r0 = 1.0e-3, r1 = 1.3e-3;
  const ContactModel law = Model(0.6, 0.45, SdsRolling(5000.0, 1.0, 0.15));
  Particles p;
  p.Add(Vec3(0.5, 0.5, 0.5), r0, kRho);
  const Vec3 n_dir = Vec3(0.3, -0.5, 0.8).normalized();
  p.Add(Vec3(0.5, 0.5, 0.5) - (r0 + r1 - 2e-6) * n_dir, r1, kRho);  // 2 um overlap; n points from 1 to 0
  p.v[0] = Vec3(0.3, 0.1, -0.03);
  p.v[1] = Vec3(-0.01, 0.04, 0.02);
  p.w[0] = Vec3(50.0, -30.0, 20.0);
  p.w[1] = Vec3(-10.0, 40.0, 60.0);
  Container box;
  DemSettings s;
  s.dt_s = 1e-8;
  s.gravity = Vec3::Zero();
  DemWorld w(p, box, law, law, s);
  ContactHistory h;
  for (int step = 0; step < 5; ++step) {
    // The reference: the same state through EvaluateContact. Velocity Verlet evaluates forces at the half-kicked
    // velocities, v(t + dt) - dt/2 F/m (at the start, at v(0)).
    const Particles& q = w.particles();
    const double half = step == 0 ? 0.0 : 0.5 * s.dt_s;
    Vec3 v[2], om[2];
    for (int g = 0; g < 2; ++g) {
      v[g] = q.v[g] - half * q.inv_mass[g] * w.forces()[g];
      om[g] = q.w[g] - half * q.inv_inertia[g] * w.torques()[g];
    }
    const Vec3 d = q.x[0] - q.x[1];
    ContactInput c;
    c.n = d.normalized();
    c.delta = r0 + r1 - d.norm();
    c.R_eff = r0 * r1 / (r0 + r1);
    c.m_eff = q.mass[0] * q.mass[1] / (q.mass[0] + q.mass[1]);
    c.v_rel = v[0] - v[1] - (r0 * om[0] + r1 * om[1]).cross(c.n);
    c.w_rel = om[0] - om[1];
    ContactOutput o;
    EvaluateContact(law, c, s.dt_s, h, o);
    const Vec3 t0 = -r0 * c.n.cross(o.tangential) + o.roll_torque_i;
    const Vec3 t1 = -r1 * c.n.cross(o.tangential) - o.roll_torque_i;
    const double f_scale = o.force_i.norm(), t_scale = t0.norm() + t1.norm();
    ASSERT_GT(o.tangential.norm(), 0.0);
    ASSERT_GT(o.roll_torque_i.norm(), 0.0);
    EXPECT_LT((w.forces()[0] - o.force_i).norm(), 1e-9 * f_scale) << "step " << step;
    EXPECT_LT((w.forces()[1] + o.force_i).norm(), 1e-9 * f_scale) << "step " << step;
    EXPECT_LT((w.torques()[0] - t0).norm(), 1e-9 * t_scale) << "step " << step;
    EXPECT_LT((w.torques()[1] - t1).norm(), 1e-9 * t_scale) << "step " << step;
    if (step == 0) {
      // Sliding and skidding: friction and rolling resistance sit on their caps.
      EXPECT_NEAR(o.tangential.norm(), 0.45 * o.normal, 1e-9 * o.normal);
      EXPECT_NEAR(o.roll_torque_i.norm(), c.R_eff * 0.15 * o.normal, 1e-9 * c.R_eff * o.normal);
    }
    w.Step();
  }
}

TEST(DemDamping, RestitutionMatchesTheConfiguredValueAtAnySpeed) {
  for (double e : {0.2, 0.5, 0.8}) {
    for (double v0 : {0.3, 3.0}) {
      const Impact hit = ImpactOnFloor(e, v0, 1e-3, 2e-8);
      std::printf("[ measure  ] restitution e=%.2f v0=%.1f m/s: %.4f\n", e, v0, hit.exit_speed / v0);
      EXPECT_NEAR(hit.exit_speed / v0, e, 0.02 * e) << "e " << e << " v0 " << v0;
    }
  }
}

TEST(DemFriction, PushedSphereRollsBelowAndSlipsAboveTheCoulombThreshold) {
  // A free sphere pushed at its centre rolls without slipping while the friction it needs, 2/7 F, stays below
  // mu m g, i.e. for F < 3.5 mu m g; beyond that it slides with a = (F - mu m g) / m.
  const double r = 5e-3, mu = 0.5, g = 9.81, dt = 2e-7;
  auto slip_and_accel = [&](double f_ratio) {
    DemWorld w = SphereOverFloor(r, r * 0.99995, Model(0.3, mu), dt, Vec3(0.0, 0.0, -g));
    w.Run(100000);  // settle on the floor
    const double m = w.particles().mass[0];
    w.SetExternalForce(0, Vec3(f_ratio * mu * m * g, 0.0, 0.0));
    w.Run(20000);
    const double v1 = w.particles().v[0].x();
    w.Run(50000);
    const Particles& p = w.particles();
    const double slip = p.v[0].x() - p.w[0].y() * r;  // contact-point speed relative to the floor
    return std::make_pair(slip, (p.v[0].x() - v1) / (50000 * dt) / g);
  };
  const auto [slip_below, a_below] = slip_and_accel(3.3);
  const auto [slip_above, a_above] = slip_and_accel(3.7);
  std::printf(
      "[ measure  ] F=3.3 mu m g: slip %.3g m/s, a/g %.4f (rolling 5/7 F/m = %.4f); F=3.7: slip %.3g, a/g %.4f "
      "(sliding %.4f)\n",
      slip_below, a_below, 5.0 / 7.0 * 3.3 * mu, slip_above, a_above, (3.7 - 1.0) * mu);
  EXPECT_LT(std::abs(slip_below), 1e-4);
  EXPECT_NEAR(a_below, 5.0 / 7.0 * 3.3 * mu, 0.01 * a_below);
  EXPECT_GT(slip_above, 1e-3);
  EXPECT_NEAR(a_above, (3.7 - 1.0) * mu, 0.01 * a_above);
}

TEST(DemRolling, RollingResistanceStopsASphereAtThePredictedDistance) {
  // Rolling without slip under a rolling torque mu_r N R: (7/5) m v dv/dt = -mu_r m g v, so d = 7 v0^2 / (10 mu_r g).
  const double r = 5e-3, mu_r = 0.15, g = 9.81, v0 = 0.3, dt = 1e-6;
  DemWorld w = SphereOverFloor(r, r * 0.99995, Model(0.3, 0.5, SdsRolling(5000.0, 1.0, mu_r)), dt, Vec3(0, 0, -g));
  w.Run(20000);
  w.mutable_particles().v[0] = Vec3(v0, 0.0, 0.0);
  w.mutable_particles().w[0] = Vec3(0.0, v0 / r, 0.0);
  const double x0 = w.particles().x[0].x();
  int steps = 0;
  while (w.particles().v[0].x() > 0.0 && steps < 10000000) {
    w.Step();
    ++steps;
  }
  const double d = w.particles().x[0].x() - x0;
  const double expected = 7.0 * v0 * v0 / (10.0 * mu_r * g);
  std::printf("[ measure  ] rolling stop distance %.5f m (theory %.5f m) after %.4f s\n", d, expected, steps * dt);
  EXPECT_NEAR(d / expected, 1.0, 0.02);
}

// Grains in a closed box with random velocities, no damping or friction: KE + gravity + Hertz energy is constant.
TEST(DemConservation, EnergyIsConservedWithoutDampingOrFriction) {
  Particles p;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double r = 1e-3;
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      for (int k = 0; k < 6; ++k) {
        p.Add(Vec3(0.003 + 0.003 * i, 0.003 + 0.003 * j, 0.003 + 0.003 * k), r * (1.0 + 0.1 * u(rng)), kRho);
        p.v.back() = Vec3(u(rng), u(rng), u(rng)) * 0.5;
      }
    }
  }
  Container box;
  box.hi = Vec3(0.021, 0.021, 0.021);
  box.has_lid = true;
  DemSettings s;
  s.dt_s = 0.05 * RayleighTimeStep(0.9e-3, kRho, HertzNormal(kE, kNu));
  const ContactModel elastic = Model(1.0, 0.0);
  DemWorld w(std::move(p), box, elastic, elastic, s);
  auto total = [&w] { return w.KineticEnergy() + w.PotentialEnergy() + w.NormalElasticEnergy(); };
  const double e0 = total(), ke0 = w.KineticEnergy();
  double worst = 0.0;
  for (int c = 0; c < 40; ++c) {
    w.Run(500);
    worst = std::max(worst, std::abs(total() - e0));
  }
  std::printf("[ measure  ] energy drift over %lld steps: %.3g J of %.3g J kinetic (%.2e)\n",
              static_cast<long long>(w.step_count()), worst, ke0, worst / ke0);
  EXPECT_LT(worst, 1e-3 * ke0);
  EXPECT_GT(w.Rebuilds(), 1);  // the neighbour list was rebuilt along the way, histories and all
}

DemWorld RandomBed(int threads, unsigned seed) {
  Particles p;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double r = 1e-3;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j)
      for (int k = 0; k < 10; ++k)
        p.Add(Vec3(0.0015 + 0.0022 * i + 1e-4 * u(rng), 0.0015 + 0.0022 * j + 1e-4 * u(rng), 0.0015 + 0.0022 * k), r,
              kRho);
  Container box;
  box.hi = Vec3(0.0235, 0.0235, 0.1);
  DemSettings s;
  s.dt_s = 2e-6;
  s.threads = threads;
  const ContactModel m = Model(0.5, 0.45, SdsRolling(5000.0, 1.0, 0.15));
  return DemWorld(std::move(p), box, m, m, s);
}

TEST(DemDeterminism, SameSeedAndThreadCountGiveBitIdenticalStates) {
  for (int threads : {1, 2}) {
    DemWorld a = RandomBed(threads, 3), b = RandomBed(threads, 3);
    a.Run(3000);
    b.Run(3000);
    EXPECT_EQ(a.particles().x, b.particles().x) << threads << " threads";
    EXPECT_EQ(a.particles().w, b.particles().w) << threads << " threads";
  }
  // And the thread count changes only rounding.
  DemWorld one = RandomBed(1, 3), two = RandomBed(2, 3);
  one.Run(500);
  two.Run(500);
  double diff = 0.0;
  for (std::size_t i = 0; i < one.particles().size(); ++i) {
    diff = std::max(diff, (one.particles().x[i] - two.particles().x[i]).norm());
  }
  EXPECT_LT(diff, 1e-9);
}

// Each grain's partners j > i closer than r_i + r_j + skin, in increasing order, by brute force.
std::vector<std::vector<std::int32_t>> RowsWithinSkin(const Particles& p, double skin) {
  std::vector<std::vector<std::int32_t>> rows(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double cut = p.radius[i] + p.radius[j] + skin;
      if ((p.x[i] - p.x[j]).squaredNorm() < cut * cut) rows[i].push_back(static_cast<std::int32_t>(j));
    }
  }
  return rows;
}

// The list's rows against the brute-force ones: the same partners, in the same (increasing) order, which the
// carry-over of the contact histories relies on.
void ExpectListIsBruteForce(const DemWorld& w, const std::string& when) {
  const auto rows = RowsWithinSkin(w.particles(), w.settings().skin_m);
  std::size_t pairs = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    ASSERT_EQ(w.NeighborsOf(static_cast<std::int64_t>(i)), rows[i]) << when << ", grain " << i;
    pairs += rows[i].size();
  }
  EXPECT_EQ(w.NeighborPairs(), pairs) << when;
}

TEST(DemNeighbors, TheListHoldsExactlyThePairsWithinTheSkinAfterEveryRebuild) {
  for (int threads : {1, 2}) {
    DemWorld w = RandomBed(threads, 5);
    ASSERT_GT(w.settings().skin_m, 0.0);
    // Built at the start from the positions then.
    ExpectListIsBruteForce(w, "at the start, " + std::to_string(threads) + " threads");
    // Falling grains force rebuilds; right after each one the list is the brute-force set again.
    int checked = 0;
    for (int s = 0; s < 20000 && checked < 5; ++s) {
      const std::int64_t before = w.Rebuilds();
      w.Step();
      if (w.Rebuilds() == before) continue;
      ExpectListIsBruteForce(w,
                             "rebuild " + std::to_string(w.Rebuilds()) + ", " + std::to_string(threads) + " threads");
      ++checked;
    }
    EXPECT_EQ(checked, 5) << "the grains fell without rebuilding the list";
  }
}

// The plate pass visits only grains listed near the plate's box; a box moved and turned through the bed, by up to
// a grain diameter per step, must still meet every grain a brute-force search finds touching it.
TEST(DemNeighbors, APlateMovedAndTurnedThroughTheBedMeetsEveryGrainTouchingIt) {
  for (int threads : {1, 2}) {
    DemWorld w = RandomBed(threads, 7);
    Plate plate;
    plate.kinematic = true;
    plate.half_extents = Vec3(0.006, 0.004, 0.0015);
    plate.center = Vec3(-0.01, 0.012, 0.012);
    w.SetPlate(plate, Model(0.5, 0.5));
    // The grains barely move in so short a step, so the plate can be placed anywhere without blowing the bed up.
    w.SetTimeStep(1e-12);
    int touching_steps = 0;
    for (int s = 0; s < 240; ++s) {
      Plate& pl = w.mutable_plate();
      const double speed = s < 120 ? 2.5e-4 : 2.0e-3;  // slower, then faster than a travel allowance per step
      pl.center.x() += speed;
      if (pl.center.x() > 0.035) pl.center.x() = -0.01;
      pl.center.z() = 0.012 + 0.004 * std::sin(0.05 * s);
      pl.pitch_rad = 0.6 * std::sin(0.03 * s);
      w.Step();
      int expected = 0;
      BoxSphereHit hit;
      const Particles& p = w.particles();
      for (std::size_t i = 0; i < p.size(); ++i) {
        expected += BoxSphereContact(pl.center, pl.half_extents, std::cos(pl.pitch_rad), std::sin(pl.pitch_rad), p.x[i],
                                     p.radius[i], &hit);
      }
      ASSERT_EQ(w.plate_loads().contacts, expected) << "step " << s << ", " << threads << " threads";
      touching_steps += expected > 0;
    }
    EXPECT_GT(touching_steps, 150) << "the plate was mostly outside the bed";
  }
}

TEST(DemNeighbors, LargeArraysAreAlignedAndKeepTheirContentsAcrossGrowth) {
  struct alignas(64) Wide {
    double v[8];
  };
  // Below and above the huge-page block size.
  for (std::size_t n : {std::size_t{10}, 3 * kLargeBlockBytes / sizeof(Wide)}) {
    LargeArray<Wide> a(n);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(a.data()) % 64, 0u) << n;
    // A huge page can only back an aligned 2 MiB range.
    if (n * sizeof(Wide) >= kLargeBlockBytes) {
      EXPECT_EQ(reinterpret_cast<std::uintptr_t>(a.data()) % kLargeBlockBytes, 0u);
    }
    for (std::size_t i = 0; i < n; ++i) a[i].v[3] = static_cast<double>(i);
    a.resize(2 * n);  // moves to a new block
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(a.data()) % 64, 0u) << n;
    for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(a[i].v[3], static_cast<double>(i)) << i;
    EXPECT_EQ(a[2 * n - 1].v[3], 0.0);  // value-initialised
  }
}

TEST(DemErrors, OverlapAtStartAndGrainsOutsideTheBoxAreRefused) {
  Particles p;
  p.Add(Vec3(0.01, 0.01, 0.01), 1e-3, kRho);
  p.Add(Vec3(0.0115, 0.01, 0.01), 1e-3, kRho);  // 0.5 mm overlap
  Container box;
  box.hi = Vec3(0.05, 0.05, 0.05);
  const ContactModel m = Model(0.5, 0.5);
  try {
    DemWorld(p, box, m, m, DemSettings{});
    FAIL();
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("particles 0 and 1 overlap by 0.0005"), std::string::npos) << e.what();
  }
  Particles out;
  out.Add(Vec3(0.06, 0.01, 0.01), 1e-3, kRho);
  EXPECT_THROW(DemWorld(out, box, m, m, DemSettings{}), core::InvalidArgument);
}

TEST(DemErrors, AnUnstableStepStopsNamingStepParticleAndCause) {
  DemWorld w = SphereOverFloor(1e-3, 1.0005e-3, Model(0.5, 0.5), 1e-3, Vec3(0, 0, -9.81));  // dt 100 x Rayleigh
  w.mutable_particles().v[0] = Vec3(0.0, 0.0, -5.0);
  try {
    w.Run(100);
    FAIL() << "an unstable run went on";
  } catch (const core::SimulationError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("DEM step"), std::string::npos) << m;
    EXPECT_NE(m.find("particle 0"), std::string::npos) << m;
    EXPECT_NE(m.find("left the container"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace granular_hopper::dem
