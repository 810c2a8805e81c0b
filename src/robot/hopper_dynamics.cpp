#include "granular_hopper/robot/hopper_dynamics.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <mutex>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/core/plate_state.h"

namespace granular_hopper::robot {

using core::FormatNumber;
using core::FormatShort;
using core::Interval;
using core::InvalidArgument;
using core::RequireIn;

namespace {
constexpr double kJetStep = 1e-4;  // rad; central differences of the linkage: error ~1e-9 m, round-off ~1e-12 m
inline int Idx(LegLink l) { return static_cast<int>(l); }
}  // namespace

double LegSpring::Energy(double beta) const {
  const double d = beta - rest_angle_rad;
  return 0.5 * stiffness_Nm_per_rad * d * d;
}

double LegSpring::Torque(double beta, double betad) const {
  const double d = beta - rest_angle_rad;
  // Rate of the deflection's magnitude: negative while the spring relaxes.
  const double relax = 0.5 * (1.0 - std::tanh((d >= 0.0 ? betad : -betad) / kJointFrictionRateRadps));
  return -(1.0 - hysteresis * relax) * stiffness_Nm_per_rad * d;
}

double LegSpring::WoundAngle() const {
  return rest_angle_rad + std::sqrt(2.0 * stored_energy_J / stiffness_Nm_per_rad);
}

// Names are the config keys', so that a refusal points at the key; the upper ends are far beyond a hopping rover's
// springs and stops (the shipped ones are 25 N m/rad, 20 J, 500 N m/rad), so only a slip of orders is refused.
void LegSpring::Validate() const {
  RequireIn("spring stiffness", stiffness_Nm_per_rad, Interval::OpenClosed(0.0, 1e4), "N m/rad");
  RequireIn("spring rest_angle", rest_angle_rad, Interval::Closed(-M_PI, M_PI), "rad");
  RequireIn("spring stored_energy", stored_energy_J, Interval::Closed(0.0, 1e4), "J");
  RequireIn("spring hysteresis", hysteresis, Interval::Closed(0.0, 0.95), "");
}

void LegStops::Validate() const {
  RequireIn("stop extension angle", extension_angle_rad, Interval::Closed(0.0, M_PI), "rad");
  RequireIn("stop compression angle", compression_angle_rad, {extension_angle_rad, M_PI, true, false}, "rad");
  RequireIn("stop stiffness", stiffness_Nm_per_rad, Interval::OpenClosed(0.0, 1e7), "N m/rad");
  RequireIn("stop damping", damping_Nms_per_rad, Interval::Closed(0.0, 1e5), "N m s/rad");
}

double LegJoint::Torque(double betad_radps) const {
  return -damping_Nms_per_rad * betad_radps - friction_Nm * std::tanh(betad_radps / kJointFrictionRateRadps);
}

void LegJoint::Validate() const {
  RequireIn("joint damping", damping_Nms_per_rad, Interval::Closed(0.0, 1e3), "N m s/rad");
  RequireIn("joint friction", friction_Nm, Interval::Closed(0.0, 1e3), "N m");
}

void FootContactSpec::Validate() const {
  RequireIn("foot segments", segments, Interval::Closed(1, 1000));
  RequireIn("foot tangential_stiffness", tangential_stiffness_N_per_m, Interval::OpenClosed(0.0, 1e9), "N/m");
  RequireIn("foot tangential_damping", tangential_damping_Ns_per_m, Interval::Closed(0.0, 1e7), "N s/m");
  RequireIn("foot pad_compliance", pad_compliance_m_per_N, Interval::Closed(0.0, 1e-2), "m/N");
}

HopperDynamics::HopperDynamics(HopperParams params, std::unique_ptr<FootBed> bed)
    : p_(std::move(params)),
      linkage_(p_.model.geometry, 0.0, 0.5 * (p_.stops.extension_angle_rad + p_.stops.compression_angle_rad)),
      bed_(std::move(bed)) {
  if (bed_) p_.dt_s = bed_->TimeStep();  // coupled at the bed's step
  p_.spring.Validate();
  p_.stops.Validate();
  p_.joint.Validate();
  p_.foot.Validate();
  RequireIn("gravity", p_.gravity_mps2, Interval::NonNegative(), "m/s^2");
  RequireIn("robot time step dt", p_.dt_s, Interval::Positive(), "s");
  const double wound = p_.spring.WoundAngle();
  if (wound > p_.stops.compression_angle_rad) {
    throw InvalidArgument("spring stored energy " + FormatShort(p_.spring.stored_energy_J) + " J needs half-opening " +
                          FormatShort(core::RadToDeg(wound)) + " deg, beyond the compression stop " +
                          FormatShort(core::RadToDeg(p_.stops.compression_angle_rad)) +
                          " deg: expected stored energy <= " +
                          FormatShort(p_.spring.Energy(p_.stops.compression_angle_rad)) + " J at this stiffness");
  }
  if (bed_ && p_.foot.pad_compliance_m_per_N > 0.0) {
    throw InvalidArgument("robot.foot.pad_compliance = " + FormatNumber(p_.foot.pad_compliance_m_per_N) +
                          " m/N: the foot on a DEM bed is rigid (its grains touch the sole itself); expected 0 with "
                          "the dem backend");
  }
  foot_laws_ = rom::MakeRomTerrainLaws(p_.terrain);
  segment_terrain_.assign(p_.foot.segments,
                          rom::RomTerrain(rom::MakeRomTerrainLaws(rom::ShareAmong(p_.terrain, p_.foot.segments))));
  const double m_foot = p_.model.leg[Idx(LegLink::kFoot)].mass_kg;
  const double critical = 2.0 * StableTimeStep(p_);
  if (!bed_ && p_.dt_s > 0.5 * critical) {
    throw InvalidArgument("robot time step dt = " + FormatNumber(p_.dt_s) + " s is out of range: expected (0, " +
                          FormatNumber(0.5 * critical) + "] s, half the critical step " + FormatNumber(critical) +
                          " s of the stiffest foot contact on the " + FormatNumber(m_foot) + " kg foot");
  }
  // On a bed the first Stand() settles the robot (seconds to minutes of grains): until then it only stands in place.
  if (bed_) {
    Place(-M_PI / 6.0);
  } else {
    Stand(-M_PI / 6.0);
  }
}

double HopperDynamics::StableTimeStep(const HopperParams& p) {
  // The stiffest law of the whole foot acting on the foot's own mass (the lightest body it moves).
  const double m_foot = p.model.leg[Idx(LegLink::kFoot)].mass_kg;
  return 0.5 * std::min(rom::RomTerrain(rom::MakeRomTerrainLaws(p.terrain)).CriticalTimeStep(m_foot),
                        2.0 / std::sqrt(p.foot.tangential_stiffness_N_per_m / m_foot));
}

HopperParams HopperDynamics::WithStableStep(HopperParams params) {
  params.dt_s = std::min(params.dt_s, 0.9 * StableTimeStep(params));
  return params;
}

Vec2 HopperDynamics::SoleSegmentOffset(int k) const {
  const int n = p_.foot.segments;
  const double x = (static_cast<double>(k) + 0.5) / n - 0.5;
  return p_.model.p_F_sole_centre_m + Vec2(x * p_.model.sole_length_m, 0.0);
}

bool HopperDynamics::SolveJets(double beta, Jets& j) const {
  const HopperModel& m = p_.model;
  LegPose poses[3];
  for (int k = 0; k < 3; ++k) {
    const std::optional<LegPose> pose = linkage_.Solve(psi_, beta + (k - 1) * kJetStep);
    if (!pose) return false;
    poses[k] = *pose;
  }
  auto point_jet = [&](auto&& at) {
    const Vec2 a = at(poses[0]), b = at(poses[1]), c = at(poses[2]);
    return PointJet{b, (c - a) / (2.0 * kJetStep), (c - 2.0 * b + a) / (kJetStep * kJetStep)};
  };
  j.body.com = PointJet{m.body.p_com_m, Vec2::Zero(), Vec2::Zero()};
  for (int i = 0; i < kNumLegLinks; ++i) {
    const LinkInertia2& li = m.leg[i];
    auto frame_angle = [&](const LegPose& p) { return p[i].angle_rad - li.frame_from_bar_rad; };
    j.leg[i].com = point_jet([&](const LegPose& p) { return Vec2(p[i].p_m + Rotate(frame_angle(p), li.p_com_m)); });
    const double a0 = frame_angle(poses[0]), a1 = frame_angle(poses[1]), a2 = frame_angle(poses[2]);
    j.leg[i].angle = a1;
    j.leg[i].dangle = std::remainder(a2 - a0, 2 * M_PI) / (2.0 * kJetStep);
    j.leg[i].ddangle = (std::remainder(a2 - a1, 2 * M_PI) - std::remainder(a1 - a0, 2 * M_PI)) / (kJetStep * kJetStep);
  }
  const int f = Idx(LegLink::kFoot);
  j.sole.resize(p_.foot.segments);
  for (int k = 0; k < p_.foot.segments; ++k) {
    const Vec2 s = SoleSegmentOffset(k);
    j.sole[k] = point_jet(
        [&](const LegPose& p) { return Vec2(p[f].p_m + Rotate(p[f].angle_rad - m.leg[f].frame_from_bar_rad, s)); });
  }
  const Vec2 p_BA = m.geometry.p_BA;
  j.axis = point_jet([&](const LegPose& p) { return Vec2(p[f].p_m - p_BA); });
  return true;
}

std::vector<double> HopperDynamics::JetInputs() const {
  // SolveJets reads the linkage (its geometry, and the stops, whose middle picks its branches and whose ends set the
  // table's range), psi, the links' centres of mass and frames, and the sole's segments: an input added there must
  // be added here, or robots that differ in it would share a table.
  const HopperModel& m = p_.model;
  const LegGeometry& g = m.geometry;
  std::vector<double> k{psi_,
                        p_.stops.extension_angle_rad,
                        p_.stops.compression_angle_rad,
                        g.thigh_m,
                        g.upper_rocker_m,
                        g.shin_m,
                        g.lower_rocker_m,
                        g.knee_ratio,
                        m.sole_length_m,
                        static_cast<double>(p_.foot.segments)};
  for (const Vec2& v : {g.p_BA, g.p_BD, g.p_KC, g.p_KE, g.p_KG0, g.p_FG, m.body.p_com_m, m.p_F_sole_centre_m}) {
    k.push_back(v.x());
    k.push_back(v.y());
  }
  for (const LinkInertia2& l : m.leg) k.insert(k.end(), {l.p_com_m.x(), l.p_com_m.y(), l.frame_from_bar_rad});
  return k;
}

namespace {
// Cubic Hermite on [0, 1] from values and slopes (already scaled by the node spacing) at both ends.
template <typename T>
T Hermite(const T& y0, const T& d0, const T& y1, const T& d1, double u) {
  const double u2 = u * u, u3 = u2 * u;
  return (2 * u3 - 3 * u2 + 1) * y0 + (u3 - 2 * u2 + u) * d0 + (-2 * u3 + 3 * u2) * y1 + (u3 - u2) * d1;
}

// Kinematics tables kept at most (a program that builds robots of ever new legs or angles clears them when full).
constexpr std::size_t kMaxCachedTables = 64;

// How far past the stops the table reaches while the leg can be assembled [rad]: the stops are penalties, and a
// spring far stiffer than them (as a fit may try) drives the leg well beyond.
constexpr double kTableReach = 1.0;
}  // namespace

HopperDynamics::JetTable HopperDynamics::BuildJetTable() const {
  // Nodes every ~0.5 deg over the stroke and a margin past both stops: Hermite interpolation then errs by
  // ~h^4 |r''''| / 384, far below a micrometre. Beyond the margin, nodes at the same spacing up to kTableReach, while
  // the leg can be assembled.
  const double margin = 0.1;
  const double lo = p_.stops.extension_angle_rad - margin, hi = p_.stops.compression_angle_rad + margin;
  const int n = std::max(16, static_cast<int>(std::ceil((hi - lo) / 0.01)));
  JetTable t;
  t.h = (hi - lo) / n;
  Jets j = jets_;
  std::vector<Jets> below;
  for (int i = 1; i * t.h <= kTableReach - margin && SolveJets(lo - i * t.h, j); ++i) below.push_back(j);
  t.beta0 = lo - static_cast<double>(below.size()) * t.h;
  t.nodes.assign(below.rbegin(), below.rend());
  for (int i = 0; i <= n; ++i) {
    const double beta = lo + i * t.h;
    if (!SolveJets(beta, j)) linkage_.SolveOrThrow(psi_, beta);  // throws, naming why the stroke cannot be assembled
    t.nodes.push_back(j);
  }
  for (int i = 1; i * t.h <= kTableReach - margin && SolveJets(hi + i * t.h, j); ++i) t.nodes.push_back(j);
  for (std::size_t i = 0; i + 1 < t.nodes.size(); ++i) {
    for (int k = 0; k < kNumLegLinks; ++k) {
      LinkJet& a = t.nodes[i].leg[k];
      a.next_angle = a.angle + std::remainder(t.nodes[i + 1].leg[k].angle - a.angle, 2 * M_PI);
    }
  }
  return t;
}

void HopperDynamics::UseJetTable() {
  // The tables built so far, by their robots' JetInputs. A fit builds thousands of robots that differ only in
  // parameters the kinematics do not read; each would otherwise solve its linkage ~1000 times before its first step.
  static std::mutex table_cache_mutex;
  static std::map<std::vector<double>, std::shared_ptr<const JetTable>> table_cache;
  const std::vector<double> key = JetInputs();
  {
    std::lock_guard<std::mutex> lock(table_cache_mutex);
    const auto it = table_cache.find(key);
    if (it != table_cache.end()) {
      table_ = it->second;
      table_psi_ = psi_;
      return;
    }
  }
  // Built outside the lock: robots at other angles build theirs meanwhile (two of the same build it twice, alike).
  table_ = std::make_shared<const JetTable>(BuildJetTable());
  table_psi_ = psi_;
  std::lock_guard<std::mutex> lock(table_cache_mutex);
  if (table_cache.size() >= kMaxCachedTables) table_cache.clear();
  table_cache.emplace(key, table_);
}

void HopperDynamics::ComputeJets(double beta, Jets& out) const {
  if (table_psi_ == psi_) {
    const JetTable& t = *table_;
    const double x = (beta - t.beta0) / t.h;
    const int n = static_cast<int>(t.nodes.size()) - 1;
    if (x >= 0.0 && x < n) {
      const int i = std::min(static_cast<int>(x), n - 1);
      const double u = x - i, h = t.h;
      const Jets& a = t.nodes[i];
      const Jets& b = t.nodes[i + 1];
      auto point = [&](const PointJet& p, const PointJet& q) {
        return PointJet{Hermite<Vec2>(p.r, h * p.dr, q.r, h * q.dr, u),
                        Hermite<Vec2>(p.dr, h * p.ddr, q.dr, h * q.ddr, u), Vec2((1 - u) * p.ddr + u * q.ddr)};
      };
      auto link = [&](const LinkJet& p, const LinkJet& q) {
        LinkJet l;
        l.com = point(p.com, q.com);
        l.angle = Hermite<double>(p.angle, h * p.dangle, p.next_angle, h * q.dangle, u);
        l.dangle = Hermite<double>(p.dangle, h * p.ddangle, q.dangle, h * q.ddangle, u);
        l.ddangle = (1 - u) * p.ddangle + u * q.ddangle;
        return l;
      };
      out.body = a.body;
      for (int k = 0; k < kNumLegLinks; ++k) out.leg[k] = link(a.leg[k], b.leg[k]);
      out.sole.resize(a.sole.size());
      for (std::size_t k = 0; k < a.sole.size(); ++k) out.sole[k] = point(a.sole[k], b.sole[k]);
      out.axis = point(a.axis, b.axis);
      return;
    }
  }
  // Outside the table (a leg driven past its reach): solved directly, or refused naming why.
  if (!SolveJets(beta, out)) linkage_.SolveOrThrow(psi_, beta);
}

Eigen::Matrix<double, 2, 4> HopperDynamics::PointJacobian(const PointJet& pj) const {
  const double c = cos_phi_, s = sin_phi_;
  auto rot = [&](const Vec2& v) { return Vec2(c * v.x() - s * v.y(), s * v.x() + c * v.y()); };
  Eigen::Matrix<double, 2, 4> A;
  A.col(0) = Vec2(1.0, 0.0);
  A.col(1) = Vec2(0.0, 1.0);
  A.col(2) = rot(Perp(pj.r));
  A.col(3) = rot(pj.dr);
  return A;
}

Vec2 HopperDynamics::RotPhi(const Vec2& v) const {
  return Vec2(cos_phi_ * v.x() - sin_phi_ * v.y(), sin_phi_ * v.x() + cos_phi_ * v.y());
}

Vec2 HopperDynamics::PointVelocity(const PointJet& pj) const { return PointJacobian(pj) * s_.qd; }

void HopperDynamics::Stand(double psi_rad) {
  Place(psi_rad);
  if (bed_) {
    SettleOnBed();
    return;
  }
  Jets j;
  ComputeJets(s_.q[3], j);
  StandOnRom(j);
}

void HopperDynamics::Place(double psi_rad) {
  RequireIn("leg axis angle psi", psi_rad, Interval::Closed(-M_PI / 2, M_PI / 2), "rad");
  const LegStops& st = p_.stops;
  linkage_.CheckStroke(psi_rad, st.extension_angle_rad, st.compression_angle_rad);
  psi_ = psi_rad;
  released_ = false;
  drive_ = LegDrive::kSpring;
  profile_.reset();
  drive_work_J_ = 0.0;
  leg_force_N_ = 0.0;
  command_work_J_ = 0.0;
  leg_command_N_ = 0.0;  // each hop starts without a commanded force
  anchor_valid_ = false;
  step_ = 0;
  for (auto& t : segment_terrain_) t.Reset();
  pads_.assign(p_.foot.segments, Pad{});
  const double beta0 = p_.spring.WoundAngle();
  s_ = HopperState{};
  s_.q[3] = beta0;
  cos_phi_ = 1.0;
  sin_phi_ = 0.0;
  if (!(table_psi_ == psi_)) UseJetTable();
  Jets j;
  ComputeJets(beta0, j);
  // Sole flat on the surface: the body origin sits above the sole by the leg's reach. The foot is parallel to the
  // body for the parallelogram leg; a non-parallel foot stands on its lowest segment.
  double lowest = std::numeric_limits<double>::infinity();
  for (const PointJet& pj : j.sole) lowest = std::min(lowest, pj.r.y());
  // The body must not reach the ground before the foot: its underside stays above the sole.
  const HopperModel& m = p_.model;
  const double underside = m.body_box_centre_m.y() - m.body_box_half_m.y();
  if (underside <= lowest) {
    throw InvalidArgument("kick-off angle " + FormatShort(core::RadToDeg(M_PI / 2 + psi_rad)) + " deg puts the foot " +
                          FormatShort((lowest - underside) * 1e3) +
                          " mm above the surface: the body's underside reaches the ground first; use a steeper "
                          "angle or a longer leg");
  }
  s_.q[1] = -lowest;
}

void HopperDynamics::StandOnRom(const Jets& j) {
  // Static sinkage under the robot's weight on virgin loading: the spring law alone carries it.
  const double weight = TotalMass() * p_.gravity_mps2;
  if (foot_laws_.spring && foot_laws_.spring->stiffness_N_per_m() > 0.0) {
    // Each segment's pad carries its share of the weight: it is compressed by the whole foot's compliance x weight.
    const double pad = p_.foot.pad_compliance_m_per_N * weight;
    const double sink = weight / foot_laws_.spring->stiffness_N_per_m();
    s_.q[1] -= sink + pad;
    for (int k = 0; k < p_.foot.segments; ++k) {
      segment_terrain_[k].Update(-(s_.q[1] + j.sole[k].r.y()) - pad);
      pads_[k] = {pad, pad, 0.0};
    }
  }
  // The standing robot's contact, so that the state before the first step reports the foot on the bed.
  contact_ = FootContact{};
  anchor_valid_ = false;
  Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
  Vec4 Q = Vec4::Zero();
  ComputeAndApplyContact(j, M, Q);
}

void HopperDynamics::SetState(const HopperState& state) {
  if (!(state.q.allFinite() && state.qd.allFinite() && std::isfinite(state.t_s))) {
    throw InvalidArgument("robot state must be finite");
  }
  s_ = state;
  cos_phi_ = std::cos(s_.q[2]);
  sin_phi_ = std::sin(s_.q[2]);
}

void HopperDynamics::SetLegCommand(double force_N) {
  if (!std::isfinite(force_N)) {
    throw InvalidArgument("leg command = " + FormatNumber(force_N) + " N must be finite");
  }
  leg_command_N_ = force_N;
}

void HopperDynamics::Release(LegDrive drive, const std::optional<core::KickoffProfile>& profile) {
  if (drive == LegDrive::kForceProfile && !profile) {
    throw InvalidArgument("robot release: a force-profile drive needs a kick-off profile");
  }
  drive_ = drive;
  profile_ = profile;
  released_ = true;
  // With a force profile the actuator replaces the spring: no spring energy is released.
  spring_energy_at_release_J_ = drive == LegDrive::kSpring ? p_.spring.Energy(s_.q[3]) : 0.0;
}

Vec2 HopperDynamics::BiasAcceleration(const PointJet& pj) const {
  const double phid = s_.qd[2], betad = s_.qd[3];
  return RotPhi(-phid * phid * pj.r + 2.0 * phid * betad * Perp(pj.dr) + betad * betad * pj.ddr);
}

namespace {
// A pad's compression d under a sole at depth z, moving into the bed at v_in: the massless pad carries what the bed
// pushes, d = c F(z - d, v_in - (d - d_last) / dt), the bed seeing the sole's depth and rate less the pad's. Implicit
// in d (backward Euler in its rate): a pad and the bed's damper in series relax within c times the damping, far shorter
// than a step. The bed pushes harder the deeper and faster it is pressed, so g(d) = d - c F has slope >= 1: |g(d)|
// bounds d's error, g(0) <= 0, and secant steps from the last steps' trend, kept inside a bisection bracket on [0, z],
// settle in two or three forces. *slope returns the last secant's slope (0: unknown, probed instead).
template <typename Force>
double SolvePad(double z, double v_in, double c, double d_last, double d_guess, double dt, double* slope,
                Force&& force) {
  if (!(z > 0.0)) return 0.0;
  auto g = [&](double d) { return d - c * force(z - d, v_in - (d - d_last) / dt); };
  constexpr double kStep = 1e-9, kTol = 1e-12;  // m
  double lo = 0.0, hi = z;
  double d = std::clamp(d_guess, lo, hi), gd = g(d);
  double d_before = d, g_before = gd;
  double s = *slope > 0.0 ? *slope : (g(d + kStep) - gd) / kStep;
  for (int i = 0; i < 60; ++i) {
    if (std::abs(gd) <= kTol) break;
    (gd > 0.0 ? hi : lo) = d;
    if (hi - lo <= kTol) break;
    double next = s > 0.0 ? d - gd / s : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) {
      if (next >= hi && hi == z && g(z) <= 0.0) return z;  // even at its surface the bed pushes the pad flat
      next = 0.5 * (lo + hi);
    }
    d_before = d;
    g_before = gd;
    d = next;
    gd = g(d);
    if (d != d_before) s = (gd - g_before) / (d - d_before);
  }
  *slope = s > 0.0 ? s : 0.0;
  return d;
}
}  // namespace

void HopperDynamics::ComputeAndApplyContact(const Jets& j, Eigen::Matrix4d& M, Vec4& Q) {
  co_moving_.clear();
  const Vec2 p_WBo = s_.p_WBo();
  FootContact c;
  double n_sum = 0.0;
  Vec2 r_weighted = Vec2::Zero(), dr_weighted = Vec2::Zero();
  double deepest = -std::numeric_limits<double>::infinity(), deepest_ever = 0.0;
  const double thrust = M_PI / 2 + psi_;  // thrust direction from the horizontal, for a foot at rest
  const double rest_angle = std::min(thrust, M_PI - thrust);
  const bool extras = !foot_laws_.extra.empty();
  // A segment's pad is 1/segments of the sole's: its compliance is segments times the whole pad's.
  const double pad_segment = p_.foot.pad_compliance_m_per_N * p_.foot.segments;
  for (int k = 0; k < p_.foot.segments; ++k) {
    const PointJet& pj = j.sole[k];
    const Vec2 p_W = p_WBo + RotPhi(pj.r);
    const Vec2 v_W = PointVelocity(pj);
    deepest = std::max(deepest, -p_W.y());
    rom::RomTerrain& terrain = segment_terrain_[k];
    // Only extra terms read the segment's intrusion angle; without them the step need not find it.
    const double angle = extras ? core::IntrusionAngle(Eigen::Vector3d(v_W.x(), 0.0, v_W.y()), rest_angle) : rest_angle;
    auto state_at = [&](double z, double v_in) {
      return extras ? terrain.StateAt(z, v_in, v_W.x(), angle)
                    : terrain.StateAt(z, v_in, v_W.x(), rest_angle, 1.0, 0.0);
    };
    double depth = -p_W.y(), v_in = -v_W.y();
    if (pad_segment > 0.0) {
      Pad& pad = pads_[k];
      const double last = pad.d_m;
      const double d = SolvePad(depth, v_in, pad_segment, last, 2.0 * last - pad.d_before_m, p_.dt_s, &pad.slope,
                                [&](double z, double v) { return terrain.Normal(state_at(z, v)).total_N; });
      pad = {d, last, pad.slope};
      depth -= d;
      v_in -= (d - last) / p_.dt_s;
    }
    terrain.Update(depth);
    deepest_ever = std::max(deepest_ever, terrain.max_depth_m());
    const rom::NormalForce nf = terrain.Normal(state_at(depth, v_in));
    // Co-moving grains under the segment (the added-mass law: m_a = k z) move with it vertically, and the grains that
    // join them while it moves in take their momentum, k v_in^2, as on the plate.
    const auto& added = terrain.laws().added_mass;
    const double m_added = added && nf.in_contact ? added->Mass(depth) : 0.0;
    const double flux_N =
        added && nf.in_contact && -v_W.y() > 0.0 ? added->mass_per_depth_kg_per_m() * v_W.y() * v_W.y() : 0.0;
    if (nf.in_contact && nf.extra.normal_mass_kg + m_added != 0.0) {
      // The grains' force is -m a_z: with a_z = J_z qdd + bias_z, m J_z^T J_z joins the mass matrix.
      const Eigen::Matrix<double, 1, 4> jz = PointJacobian(pj).row(1);
      const double m = nf.extra.normal_mass_kg + m_added, bias_z = BiasAcceleration(pj).y();
      M += m * jz.transpose() * jz;
      Q -= jz.transpose() * (m * bias_z);
      co_moving_.push_back({m, jz, bias_z, v_W.y()});
    }
    if (!nf.in_contact || nf.total_N + flux_N <= 0.0) continue;
    ++c.segments_in_contact;
    const double n = nf.total_N + flux_N;
    Q += PointJacobian(pj).transpose() * Vec2(0.0, n);
    c.normal_power_W += n * v_W.y();
    n_sum += n;
    r_weighted += n * pj.r;
    dr_weighted += n * pj.dr;
  }
  c.max_depth_m = deepest;
  c.n_N = n_sum;
  if (n_sum > 0.0) {
    c.in_contact = true;
    const PointJet cop{r_weighted / n_sum, dr_weighted / n_sum, Vec2::Zero()};
    c.p_W_pressure = p_WBo + RotPhi(cop.r);
    const Vec2 v_cop = PointVelocity(cop);
    c.intrusion_angle_rad = core::IntrusionAngle(Eigen::Vector3d(v_cop.x(), 0.0, v_cop.y()), rest_angle);
    c.mu = foot_laws_.friction ? foot_laws_.friction->Mu(c.intrusion_angle_rad) : 0.0;
    // The stick spring holds a point of the sole (its centre), not the centre of pressure: that one jumps along the
    // sole as segments touch down and lift off, and a spring on it would snap by the jump, the stick-slip chattering
    // with it.
    const PointJet sole = SoleCentreJet(j);
    const double x_sole = p_WBo.x() + RotPhi(sole.r).x(), v_sole = PointVelocity(sole).x();
    if (!anchor_valid_) {
      anchor_valid_ = true;
      anchor_x_m_ = x_sole;
    }
    const double k_t = p_.foot.tangential_stiffness_N_per_m;
    double f_t = -k_t * (x_sole - anchor_x_m_) - p_.foot.tangential_damping_Ns_per_m * v_sole;
    const double cap = c.mu * n_sum;
    if (std::abs(f_t) > cap) {
      f_t = std::copysign(cap, f_t);
      anchor_x_m_ = x_sole + f_t / k_t;  // slipping: the spring is held at the Coulomb cap
    }
    // The tangential extra terms act once, on the whole foot at its centre of pressure, beside the Coulomb spring.
    if (extras) {
      rom::ContactState cs;
      cs.depth_m = deepest;
      cs.max_depth_m = deepest_ever;
      cs.v_in_mps = -v_cop.y();
      cs.v_slip_mps = v_cop.x();
      cs.angle_rad = c.intrusion_angle_rad;
      cs.sin_angle = std::sin(cs.angle_rad);
      cs.cos_angle = std::cos(cs.angle_rad);
      f_t += rom::SumExtraTerms(foot_laws_.extra, cs).tangential_N;
    }
    c.f_friction_N = f_t;
    c.friction_power_W = f_t * v_cop.x();
    Q += PointJacobian(cop).transpose() * Vec2(f_t, 0.0);
  } else {
    anchor_valid_ = false;
  }
  contact_ = c;
}

namespace {
constexpr std::size_t kMaxSettled = 8;      // settled beds kept (one per kick-off angle), ~30 MB each at 40k grains
constexpr double kSettleForceTol = 0.01;    // the standing foot carries the weight to 1 %
constexpr double kSettleHold_s = 2e-3;      // ... at rest, for this long in a row
constexpr double kSettleSpeed_mps = 1e-3;   // at rest: the body origin slower than this
constexpr double kSettleRate_radps = 1e-2;  // and the body turning slower than this
// While it settles (only then), the robot's motion is damped at this rate: the grains' tangential contacts are
// stiff and lightly damped, and the robot would rock on them for a second before coming to rest.
constexpr double kSettleDamping_per_s = 100.0;
}  // namespace

HopperDynamics::PointJet HopperDynamics::SoleCentreJet(const Jets& j) const {
  PointJet c{Vec2::Zero(), Vec2::Zero(), Vec2::Zero()};
  const double n = static_cast<double>(j.sole.size());
  for (const PointJet& pj : j.sole) {  // the segments are symmetric about the sole centre
    c.r += pj.r / n;
    c.dr += pj.dr / n;
    c.ddr += pj.ddr / n;
  }
  return c;
}

FootMotion HopperDynamics::FootOf(const Jets& j) const {
  const PointJet c = SoleCentreJet(j);
  const LinkJet& foot = j.leg[Idx(LegLink::kFoot)];
  FootMotion f;
  f.p_WSo = s_.p_WBo() + RotPhi(c.r);
  f.v_WSo = PointVelocity(c);
  f.angle_rad = s_.q[2] + foot.angle;
  f.w_radps = s_.qd[2] + foot.dangle * s_.qd[3];
  return f;
}

FootMotion HopperDynamics::Foot() const {
  Jets j;
  ComputeJets(s_.q[3], j);
  return FootOf(j);
}

void HopperDynamics::ApplyBedLoad(const Jets& j, Vec4& Q) {
  const FootLoad& load = bed_->Load();
  const LinkJet& foot = j.leg[Idx(LegLink::kFoot)];
  Q += PointJacobian(SoleCentreJet(j)).transpose() * load.F_So_W;
  Q += Vec4(0.0, 0.0, 1.0, foot.dangle) * load.M_So_Nm;  // the foot turns at phid + angle' betad
  const FootMotion f = FootOf(j);
  FootContact c;
  c.in_contact = load.contacts > 0;
  c.segments_in_contact = load.contacts;
  const double n = load.F_So_W.y(), t = load.F_So_W.x();
  c.n_N = n;
  c.f_friction_N = t;
  c.mu = n > 0.0 ? std::abs(t) / n : 0.0;
  const double thrust = M_PI / 2 + psi_;
  c.intrusion_angle_rad =
      core::IntrusionAngle(Eigen::Vector3d(f.v_WSo.x(), 0.0, f.v_WSo.y()), std::min(thrust, M_PI - thrust));
  // Centre of pressure along the sole: where the normal force alone would give the moment about So.
  const double half = 0.5 * p_.model.sole_length_m;
  const double d = n > 0.0 ? std::clamp(load.M_So_Nm / n, -half, half) : 0.0;
  c.p_W_pressure = f.p_WSo + Rotate(f.angle_rad, Vec2(d, 0.0));
  const Vec2 tip = Rotate(f.angle_rad, Vec2(half, 0.0));
  c.max_depth_m = -std::min((f.p_WSo + tip).y(), (f.p_WSo - tip).y());
  c.moment_So_Nm = load.M_So_Nm;
  c.normal_power_W = n * f.v_WSo.y() + load.M_So_Nm * f.w_radps;
  c.friction_power_W = t * f.v_WSo.x();
  contact_ = c;
}

void HopperDynamics::SettleOnBed() {
  // The same angle reached by another rounding (60 deg - 90 deg against -30 deg) is the same stand.
  const auto it = settled_.lower_bound(psi_ - 1e-9);
  if (it != settled_.end() && it->first <= psi_ + 1e-9) {
    s_ = it->second.state;
    contact_ = it->second.contact;
    bed_ = it->second.bed->Clone();
    settle_time_s_ = it->second.settle_time_s;
    cos_phi_ = std::cos(s_.q[2]);
    sin_phi_ = std::sin(s_.q[2]);
    return;
  }
  bed_->Reset(Foot());
  {
    Jets j;
    ComputeJets(s_.q[3], j);
    Vec4 Q = Vec4::Zero();
    ApplyBedLoad(j, Q);
  }
  // Latched, the robot sinks into the bed until the grains carry it.
  const double weight = TotalMass() * p_.gravity_mps2;
  const std::int64_t max_steps = std::llround(bed_->SettleTimeMax() / p_.dt_s);
  const std::int64_t hold = std::max<std::int64_t>(1, std::llround(kSettleHold_s / p_.dt_s));
  std::int64_t calm = 0, k = 0;
  const double keep = 1.0 - kSettleDamping_per_s * p_.dt_s;
  for (; k < max_steps && calm < hold; ++k) {
    Step();
    s_.qd *= keep;
    if (settle_progress_ && k % 1000 == 999)
      settle_progress_(static_cast<double>(k + 1) * p_.dt_s, bed_->SettleTimeMax());
    const bool still = std::abs(contact_.n_N - weight) <= kSettleForceTol * weight && s_.qd.head<2>().norm() < 1e-3 &&
                       std::abs(s_.qd[2]) < 1e-2;
    calm = still ? calm + 1 : 0;
  }
  settle_time_s_ = static_cast<double>(k) * p_.dt_s;
  // The hop starts from rest at t = 0.
  s_.qd.setZero();
  s_.t_s = 0.0;
  step_ = 0;
  if (settled_.size() >= kMaxSettled) settled_.erase(settled_.begin());
  settled_[psi_] = Settled{s_, contact_, bed_->Clone(), settle_time_s_};
}

void HopperDynamics::Step() {
  Jets& j = jets_;
  ComputeJets(s_.q[3], j);
  const double betad = s_.qd[3];

  Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
  Vec4 Q = Vec4::Zero();
  const Vec2 g(0.0, -p_.gravity_mps2);
  auto add_link = [&](const LinkJet& lj, double mass, double inertia) {
    const Eigen::Matrix<double, 2, 4> A = PointJacobian(lj.com);
    const Vec4 b(0.0, 0.0, 1.0, lj.dangle);
    M += mass * A.transpose() * A + inertia * b * b.transpose();
    // Velocity-product accelerations: with qdd = 0 the centre of mass still accelerates by R(-phid^2 r +
    // 2 phid betad J r' + betad^2 r''), and the link turns faster by angle'' betad^2.
    const Vec2 a_bias = BiasAcceleration(lj.com);
    const double w_bias = lj.ddangle * betad * betad;
    Q += A.transpose() * (mass * (g - a_bias)) - b * (inertia * w_bias);
  };
  add_link(j.body, p_.model.body.mass_kg, p_.model.body.inertia_kgm2);
  for (int i = 0; i < kNumLegLinks; ++i) add_link(j.leg[i], p_.model.leg[i].mass_kg, p_.model.leg[i].inertia_kgm2);

  // Leg drive and stops act on beta.
  const double beta = s_.q[3];
  const double dl_dbeta = j.axis.r.norm() > 0.0 ? j.axis.r.dot(j.axis.dr) / j.axis.r.norm() : 0.0;
  double q_beta = 0.0;
  if (released_) {
    if (drive_ == LegDrive::kSpring) {
      q_beta += p_.spring.Torque(beta, betad);
      leg_force_N_ = dl_dbeta != 0.0 ? q_beta / dl_dbeta : 0.0;
    } else {
      leg_force_N_ = profile_->Force(s_.t_s);
      q_beta += leg_force_N_ * dl_dbeta;  // pushes hip and ankle apart: positive work as the leg lengthens
      drive_work_J_ += leg_force_N_ * dl_dbeta * betad * p_.dt_s;
    }
    if (leg_command_N_ != 0.0) {
      q_beta += leg_command_N_ * dl_dbeta;
      // Energy used counts what the actuator puts in; braking the leg returns nothing (no regeneration).
      command_work_J_ += std::max(0.0, leg_command_N_ * dl_dbeta * betad) * p_.dt_s;
    }
  }
  const LegStops& st = p_.stops;
  if (beta < st.extension_angle_rad) {
    q_beta += st.stiffness_Nm_per_rad * (st.extension_angle_rad - beta) - st.damping_Nms_per_rad * betad;
  } else if (beta > st.compression_angle_rad) {
    q_beta += st.stiffness_Nm_per_rad * (st.compression_angle_rad - beta) - st.damping_Nms_per_rad * betad;
  }
  q_beta += p_.joint.Torque(betad);
  Q[3] += q_beta;
  if (bed_) {
    ApplyBedLoad(j, Q);
  } else {
    ComputeAndApplyContact(j, M, Q);
  }

  Vec4 qdd = Vec4::Zero();
  bool positive = true;
  auto solve = [&](const auto& ldlt, auto&& qdd_part, const auto& q_part) {
    positive = ldlt.info() == Eigen::Success && ldlt.isPositive();
    qdd_part = ldlt.solve(q_part);
  };
  if (released_) {
    solve(M.ldlt(), qdd, Q);
  } else {
    // Latched: the leg is rigid, beta stays where it was wound.
    solve(Eigen::Matrix3d(M.topLeftCorner<3, 3>()).ldlt(), qdd.head<3>(), Q.head<3>());
  }
  if (!co_moving_.empty() && !positive) {
    double m = 0.0;
    for (const CoMovingMass& cm : co_moving_) m += cm.mass_kg;
    throw core::SimulationError("hopper: the inertial extra terms give the foot a co-moving mass of " +
                                FormatNumber(m) + " kg at t = " + FormatNumber(s_.t_s) +
                                " s, which leaves the robot no positive mass: a negative added mass cannot be "
                                "integrated; expected terms whose mass keeps the robot's positive");
  }
  // The co-moving grains' force, now that the acceleration is known, for the foot force and the work metrics.
  for (const CoMovingMass& cm : co_moving_) {
    const double f_z = -cm.mass_kg * (cm.jacobian_z.dot(qdd) + cm.bias_z_mps2);
    contact_.n_N += f_z;
    contact_.normal_power_W += f_z * cm.v_z_mps;
  }
  if (!bed_ && contact_.in_contact) {
    // The ROM's forces as one at the centre of pressure: their moment about the sole centre.
    const Vec2 r = contact_.p_W_pressure - (s_.p_WBo() + RotPhi(SoleCentreJet(j).r));
    contact_.moment_So_Nm = r.x() * contact_.n_N - r.y() * contact_.f_friction_N;
  }
  s_.qd += p_.dt_s * qdd;
  if (!released_) s_.qd[3] = 0.0;
  s_.q += p_.dt_s * s_.qd;
  s_.t_s += p_.dt_s;
  cos_phi_ = std::cos(s_.q[2]);
  sin_phi_ = std::sin(s_.q[2]);
  ++step_;
  if (released_ && drive_ == LegDrive::kSpring) {
    drive_work_J_ = spring_energy_at_release_J_ - p_.spring.Energy(s_.q[3]);
  }
  if (!s_.q.allFinite() || !s_.qd.allFinite()) {
    throw core::SimulationError("hopper: state is not finite at step " + std::to_string(step_) + " (t = " +
                                FormatNumber(s_.t_s) + " s, foot normal force " + FormatNumber(contact_.n_N) + " N)");
  }
  if (bed_) {
    ComputeJets(s_.q[3], j);
    bed_->Advance(FootOf(j));  // the grains' step, with the foot where the robot has just put it
  }
}

HopperKinematics HopperDynamics::Kinematics() const {
  Jets j;
  ComputeJets(s_.q[3], j);
  const double phi = s_.q[2];
  HopperKinematics k;
  k.body = {s_.p_WBo(), phi};
  const LegPose pose = linkage_.SolveOrThrow(psi_, s_.q[3]);
  double m_sum = p_.model.body.mass_kg;
  Vec2 pm = m_sum * (s_.p_WBo() + RotPhi(j.body.com.r));
  Vec2 vm = m_sum * PointVelocity(j.body.com);
  for (int i = 0; i < kNumLegLinks; ++i) {
    k.leg[i] = {s_.p_WBo() + RotPhi(pose[i].p_m), phi + pose[i].angle_rad - p_.model.leg[i].frame_from_bar_rad};
    const double mi = p_.model.leg[i].mass_kg;
    m_sum += mi;
    pm += mi * (s_.p_WBo() + RotPhi(j.leg[i].com.r));
    vm += mi * PointVelocity(j.leg[i].com);
  }
  k.p_W_com = pm / m_sum;
  k.v_W_com = vm / m_sum;
  const int f = Idx(LegLink::kFoot);
  const PointJet sole = [&] {
    PointJet c{Vec2::Zero(), Vec2::Zero(), Vec2::Zero()};
    for (const PointJet& pj : j.sole) {
      c.r += pj.r / j.sole.size();
      c.dr += pj.dr / j.sole.size();
    }
    return c;
  }();
  k.p_W_sole_centre = s_.p_WBo() + RotPhi(sole.r);
  k.v_W_sole_centre = PointVelocity(sole);
  k.sole_angle_rad = k.leg[f].angle_rad;
  return k;
}

double HopperDynamics::KineticEnergy() const {
  Jets j;
  ComputeJets(s_.q[3], j);
  double e = 0.0;
  auto add = [&](const LinkJet& lj, double mass, double inertia) {
    const Vec2 v = PointVelocity(lj.com);
    const double w = s_.qd[2] + lj.dangle * s_.qd[3];
    e += 0.5 * mass * v.squaredNorm() + 0.5 * inertia * w * w;
  };
  add(j.body, p_.model.body.mass_kg, p_.model.body.inertia_kgm2);
  for (int i = 0; i < kNumLegLinks; ++i) add(j.leg[i], p_.model.leg[i].mass_kg, p_.model.leg[i].inertia_kgm2);
  return e;
}

double HopperDynamics::SpringEnergy() const {
  return released_ && drive_ == LegDrive::kForceProfile ? 0.0 : p_.spring.Energy(s_.q[3]);
}

double HopperDynamics::StopEnergy() const {
  const LegStops& st = p_.stops;
  const double beta = s_.q[3];
  double d = 0.0;
  if (beta < st.extension_angle_rad) d = st.extension_angle_rad - beta;
  if (beta > st.compression_angle_rad) d = beta - st.compression_angle_rad;
  return 0.5 * st.stiffness_Nm_per_rad * d * d;
}

}  // namespace granular_hopper::robot
