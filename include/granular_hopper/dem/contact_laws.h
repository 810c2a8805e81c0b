// DEM contact laws as separate pieces, in the style of LAMMPS `pair_style granular`:
//   normal     hertz/material   F_ne = (4/3) E* sqrt(R* d) d
//   damping    tsuji            F_nd = -alpha(e) sqrt(m* k_n) v_n, k_n = (4/3) E* sqrt(R* d)
//   tangential mindlin          k_t = 8 G* sqrt(R* d), history spring, damping x_t eta_n, Coulomb cap mu F_n
//   rolling    sds              spring-dashpot-slider on the rolling displacement, cap mu_r F_n
// Each piece validates its own coefficients; ContactModel composes them for one pair of materials and the
// inline kernel below evaluates one contact. Same materials on both sides (grains, walls and plate share E, nu).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

namespace granular_hopper::dem {

using Vec3 = Eigen::Vector3d;

/// Hertz normal force between two bodies of one elastic material (E, nu).
class HertzNormal {
 public:
  HertzNormal(double youngs_modulus_Pa, double poisson_ratio);
  double youngs_modulus_Pa() const { return E_; }
  double poisson_ratio() const { return nu_; }
  /// E* with 1/E* = 2 (1 - nu^2) / E.
  double EffectiveModulus() const { return E_ / (2.0 * (1.0 - nu_ * nu_)); }
  /// G* with 1/G* = 4 (2 - nu)(1 + nu) / E (LAMMPS' mindlin NULL).
  double EffectiveShearModulus() const { return E_ / (4.0 * (2.0 - nu_) * (1.0 + nu_)); }
  /// Shear modulus G of the material, for the Rayleigh time step.
  double ShearModulus() const { return E_ / (2.0 * (1.0 + nu_)); }

 private:
  double E_;
  double nu_;
};

/// Normal viscous damping that gives a coefficient of restitution e for a Hertz contact (Tsuji et al. 1992):
/// eta_n = alpha(e) sqrt(m* k_n). alpha is found by solving the dimensionless collision, not by a fit, so the
/// restitution of a head-on impact matches e to the integration error, whatever the speed.
class RestitutionDamping {
 public:
  explicit RestitutionDamping(double restitution);
  double restitution() const { return e_; }
  double alpha() const { return alpha_; }
  /// alpha for restitution e in [0.01, 1]; 0 for e = 1.
  static double AlphaForRestitution(double e);
  /// Restitution of the dimensionless Hertz-Tsuji collision with damping alpha (the inverse of the above).
  static double RestitutionForAlpha(double alpha);

 private:
  double e_;
  double alpha_;
};

/// Mindlin tangential spring with history, tangential damping ratio x_t (eta_t = x_t eta_n) and Coulomb cap.
class MindlinTangential {
 public:
  MindlinTangential(double friction, double damping_ratio);
  double friction() const { return mu_; }
  double damping_ratio() const { return x_t_; }

 private:
  double mu_;
  double x_t_;
};

/// Rolling resistance, spring-dashpot-slider (LAMMPS `rolling sds`): F_r = -k_r xi_r - gamma_r v_roll, capped
/// at mu_r F_n; the torque is R* n x F_r.
class SdsRolling {
 public:
  SdsRolling(double stiffness_N_per_m, double damping_Ns_per_m, double friction);
  double stiffness_N_per_m() const { return k_; }
  double damping_Ns_per_m() const { return g_; }
  double friction() const { return mu_; }

 private:
  double k_;
  double g_;
  double mu_;
};

/// The composed law for one pair of materials, with its constants precomputed for the kernel.
struct ContactModel {
  ContactModel(HertzNormal normal, RestitutionDamping damping, MindlinTangential tangential,
               std::optional<SdsRolling> rolling);
  HertzNormal normal;
  RestitutionDamping damping;
  MindlinTangential tangential;
  std::optional<SdsRolling> rolling;
  // Kernel constants.
  double four_thirds_E_eff;
  double eight_G_eff;
  double alpha;
  double mu;
  double x_t;
  double k_roll, gamma_roll, mu_roll;  // zero when there is no rolling law
};

/// Tangential and rolling displacement histories of one contact (zero when it opens).
struct ContactHistory {
  Vec3 tangential = Vec3::Zero();
  Vec3 rolling = Vec3::Zero();
  void Clear() {
    tangential.setZero();
    rolling.setZero();
  }
};

/// One contact between body i and body j (j may be a wall: infinite radius, at rest).
struct ContactInput {
  Vec3 n;        // unit normal from j to i
  double delta;  // overlap > 0
  double R_eff;  // R* = R_i R_j / (R_i + R_j)
  double m_eff;  // m* = m_i m_j / (m_i + m_j)
  Vec3 v_rel;    // velocity of i's contact point relative to j's (translation and rotation)
  Vec3 w_rel;    // omega_i - omega_j
};

struct ContactOutput {
  Vec3 force_i;        // force on i (j gets the opposite)
  Vec3 tangential;     // the tangential (friction) part of force_i
  double normal;       // normal force magnitude (>= 0)
  Vec3 roll_torque_i;  // rolling-resistance torque on i (j gets the opposite)
};

namespace internal {

/// Keeps a history vector xi in the tangent plane of unit normal n, at its old length. Branch-free (selects, not
/// jumps) so that a loop over contacts vectorizes; xi = 0 stays 0.
[[gnu::always_inline]] inline void RotateIntoPlane(const double n[3], double xi[3]) {
  const double len2 = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2];
  const double s = xi[0] * n[0] + xi[1] * n[1] + xi[2] * n[2];
  for (int a = 0; a < 3; ++a) xi[a] -= s * n[a];
  const double new2 = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2];
  // Every value is computed before it is selected: a vectorizing compiler must not see a branch.
  const double grow = std::sqrt(len2 / std::max(new2, std::numeric_limits<double>::min()));
  const double scale = new2 > 0.0 ? grow : 1.0;
  for (int a = 0; a < 3; ++a) xi[a] *= scale;
}

/// Scales f to at most `cap` in length; when it was longer, the history spring is reset to the one that gives the
/// capped force, xi = -(f + eta v) / k (sliding). Branch-free, as above.
[[gnu::always_inline]] inline void CapAndSlide(double cap, double k, double eta, const double v[3], double f[3],
                                               double xi[3]) {
  const double mag2 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
  const bool slip = mag2 > cap * cap;
  const double shrink = cap / std::sqrt(std::max(mag2, std::numeric_limits<double>::min()));
  const double scale = slip ? shrink : 1.0;
  const double inv_k = 1.0 / k;
  for (int a = 0; a < 3; ++a) {
    f[a] *= scale;
    const double slid = -(f[a] + eta * v[a]) * inv_k;
    xi[a] = slip ? slid : xi[a];
  }
}

}  // namespace internal

/// The contact law on plain doubles: n (unit, from j to i), overlap delta > 0, R*, m*, the contact-point velocity
/// of i relative to j and omega_i - omega_j. Advances the tangential (ht) and rolling (hr) histories by dt and
/// returns the force on i, its tangential part, the normal force and the rolling torque on i. Free of branches
/// on the data, so the grain-grain kernel runs it over many contacts at once in vector registers; kRolling is
/// whether the model has a rolling law (m.k_roll > 0).
template <bool kRolling>
[[gnu::always_inline]] inline void ContactLaw(const ContactModel& m, double dt, const double n[3], double delta,
                                              double R_eff, double m_eff, const double v_rel[3], const double w_rel[3],
                                              double ht[3], double hr[3], double f_i[3], double f_t[3], double& f_n,
                                              double t_roll[3]) {
  const double a = std::sqrt(R_eff * delta);
  const double k_n = m.four_thirds_E_eff * a;
  const double eta_n = m.alpha * std::sqrt(m_eff * k_n);
  const double v_n = v_rel[0] * n[0] + v_rel[1] * n[1] + v_rel[2] * n[2];
  // limit_damping: the pair never attracts.
  f_n = std::max(0.0, k_n * delta - eta_n * v_n);
  double v_t[3];
  for (int c = 0; c < 3; ++c) v_t[c] = v_rel[c] - v_n * n[c];

  internal::RotateIntoPlane(n, ht);
  const double k_t = m.eight_G_eff * a;
  const double eta_t = m.x_t * eta_n;
  for (int c = 0; c < 3; ++c) {
    ht[c] += v_t[c] * dt;
    f_t[c] = -k_t * ht[c] - eta_t * v_t[c];
  }
  internal::CapAndSlide(m.mu * f_n, k_t, eta_t, v_t, f_t, ht);
  for (int c = 0; c < 3; ++c) f_i[c] = f_n * n[c] + f_t[c];

  if constexpr (kRolling) {
    // v_roll = R* w_rel x n
    const double v_roll[3] = {R_eff * (w_rel[1] * n[2] - w_rel[2] * n[1]), R_eff * (w_rel[2] * n[0] - w_rel[0] * n[2]),
                              R_eff * (w_rel[0] * n[1] - w_rel[1] * n[0])};
    internal::RotateIntoPlane(n, hr);
    double f_r[3];
    for (int c = 0; c < 3; ++c) {
      hr[c] += v_roll[c] * dt;
      f_r[c] = -m.k_roll * hr[c] - m.gamma_roll * v_roll[c];
    }
    internal::CapAndSlide(m.mu_roll * f_n, m.k_roll, m.gamma_roll, v_roll, f_r, hr);
    // R* n x f_r
    t_roll[0] = R_eff * (n[1] * f_r[2] - n[2] * f_r[1]);
    t_roll[1] = R_eff * (n[2] * f_r[0] - n[0] * f_r[2]);
    t_roll[2] = R_eff * (n[0] * f_r[1] - n[1] * f_r[0]);
  } else {
    for (int c = 0; c < 3; ++c) t_roll[c] = 0.0;
  }
}

/// Evaluates one contact and advances its history by dt (ContactLaw on Eigen types). The tangential torques
/// follow from force and radii (-R_i n x F_t on i, -R_j n x F_t on j); the caller applies them.
[[gnu::always_inline]] inline void EvaluateContact(const ContactModel& m, const ContactInput& c, double dt,
                                                   ContactHistory& h, ContactOutput& out) {
  double f_i[3], f_t[3], t_roll[3];
  if (m.k_roll > 0.0) {
    ContactLaw<true>(m, dt, c.n.data(), c.delta, c.R_eff, c.m_eff, c.v_rel.data(), c.w_rel.data(), h.tangential.data(),
                     h.rolling.data(), f_i, f_t, out.normal, t_roll);
  } else {
    ContactLaw<false>(m, dt, c.n.data(), c.delta, c.R_eff, c.m_eff, c.v_rel.data(), c.w_rel.data(), h.tangential.data(),
                      h.rolling.data(), f_i, f_t, out.normal, t_roll);
  }
  out.force_i = Vec3(f_i[0], f_i[1], f_i[2]);
  out.tangential = Vec3(f_t[0], f_t[1], f_t[2]);
  out.roll_torque_i = Vec3(t_roll[0], t_roll[1], t_roll[2]);
}

/// Rayleigh critical time step of a grain of radius R and density rho [s].
double RayleighTimeStep(double radius_m, double density_kg_m3, const HertzNormal& normal);

}  // namespace granular_hopper::dem
