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
#include <cmath>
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

/// Evaluates one contact and advances its history by dt. The tangential torques follow from force and
/// radii (-R_i n x F_t on i, -R_j n x F_t on j); the caller applies them.
[[gnu::always_inline]] inline void EvaluateContact(const ContactModel& m, const ContactInput& c, double dt,
                                                   ContactHistory& h, ContactOutput& out) {
  const double a = std::sqrt(c.R_eff * c.delta);
  const double k_n = m.four_thirds_E_eff * a;
  const double eta_n = m.alpha * std::sqrt(c.m_eff * k_n);
  const double v_n = c.v_rel.dot(c.n);
  // limit_damping: the pair never attracts.
  const double f_n = std::max(0.0, k_n * c.delta - eta_n * v_n);
  const Vec3 v_t = c.v_rel - v_n * c.n;

  // Keep the history in the current tangent plane, at its old length.
  auto rotate_into_plane = [&c](Vec3& xi) {
    const double len2 = xi.squaredNorm();
    if (len2 == 0.0) return;
    xi -= xi.dot(c.n) * c.n;
    const double new2 = xi.squaredNorm();
    if (new2 > 0.0) xi *= std::sqrt(len2 / new2);
  };

  rotate_into_plane(h.tangential);
  h.tangential += v_t * dt;
  const double k_t = m.eight_G_eff * a;
  const double eta_t = m.x_t * eta_n;
  Vec3 f_t = -k_t * h.tangential - eta_t * v_t;
  const double f_t_cap = m.mu * f_n;
  const double f_t_mag2 = f_t.squaredNorm();
  if (f_t_mag2 > f_t_cap * f_t_cap) {
    f_t *= f_t_cap / std::sqrt(f_t_mag2);
    h.tangential = -(f_t + eta_t * v_t) / k_t;
  }

  out.normal = f_n;
  out.tangential = f_t;
  out.force_i = f_n * c.n + f_t;

  if (m.k_roll > 0.0) {
    const Vec3 v_roll = c.R_eff * c.w_rel.cross(c.n);
    rotate_into_plane(h.rolling);
    h.rolling += v_roll * dt;
    Vec3 f_r = -m.k_roll * h.rolling - m.gamma_roll * v_roll;
    const double f_r_cap = m.mu_roll * f_n;
    const double f_r_mag2 = f_r.squaredNorm();
    if (f_r_mag2 > f_r_cap * f_r_cap) {
      f_r *= f_r_cap / std::sqrt(f_r_mag2);
      h.rolling = -(f_r + m.gamma_roll * v_roll) / m.k_roll;
    }
    out.roll_torque_i = c.R_eff * c.n.cross(f_r);
  } else {
    out.roll_torque_i.setZero();
  }
}

/// Rayleigh critical time step of a grain of radius R and density rho [s].
double RayleighTimeStep(double radius_m, double density_kg_m3, const HertzNormal& normal);

}  // namespace granular_hopper::dem
