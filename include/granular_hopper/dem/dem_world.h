// A bed of spheres in a box container, optionally with a rigid plate driven along one axis.
//
// Particles are stored as arrays (one vector per quantity). Pair contacts come from a half Verlet list with
// a skin, rebuilt when a grain has moved half the skin; the tangential and rolling histories travel with the
// list. Velocity Verlet (as LAMMPS nve/sphere). Forces are summed per thread and reduced in thread order, so
// the same input and thread count give bit-identical results.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "granular_hopper/dem/contact_laws.h"
#include "granular_hopper/dem/large_array.h"

namespace granular_hopper::dem {

/// Volume of a sphere of radius r [m^3].
inline double SphereVolume(double r_m) { return 4.0 / 3.0 * 3.14159265358979323846 * r_m * r_m * r_m; }

struct Particles {
  std::vector<Vec3> x, v, w;  // position, velocity, angular velocity (world)
  std::vector<double> radius, mass, inv_mass, inv_inertia;

  std::size_t size() const { return x.size(); }
  void Add(const Vec3& position, double radius_m, double density_kg_m3);
  void Reserve(std::size_t n);
};

/// Every array of p as checkpoint records (core/binary_io.h), and back; ReadParticles throws std::runtime_error
/// naming what is truncated or of another build.
void WriteParticles(std::ostream& out, const Particles& p);
void ReadParticles(std::istream& in, Particles* p);

/// Axis-aligned container: walls at lo.x, hi.x, lo.y, hi.y and the floor lo.z; a lid at hi.z only if has_lid.
struct Container {
  Vec3 lo = Vec3::Zero();
  Vec3 hi = Vec3::Ones();
  bool has_lid = false;
  int NumWalls() const { return has_lid ? 6 : 5; }
};

/// v turned in the x-z plane by the angle whose cosine and sine are c, s (+ turns x toward +z).
inline Vec3 TurnXZ(double c, double s, const Vec3& v) {
  return Vec3(c * v.x() - s * v.z(), v.y(), s * v.x() + c * v.z());
}

/// Rigid box. Either driven (the plate study): it does not rotate and moves only along `axis`, pushed by
/// `drive_force_N` along it; or kinematic (a robot's foot): its owner sets its pose and twist in the x-z plane
/// before each step, and DemWorld only reports the grains' loads on it.
struct Plate {
  Vec3 half_extents = Vec3(0.075, 0.025, 0.005);  // length/2 (x), width/2 (y), thickness/2 (z)
  Vec3 center = Vec3::Zero();                     // geometric centre
  Vec3 velocity = Vec3::Zero();
  Vec3 axis = Vec3(0.0, 0.0, -1.0);  // unit
  double mass_kg = 0.585;            // also the body's mass in the grain contacts' effective mass
  double drive_force_N = 0.0;
  bool kinematic = false;
  // Rotation in the x-z plane, + turning the box's x toward +z (nose up: a rotation of -pitch about +y), and its
  // rate. Only a kinematic box turns.
  double pitch_rad = 0.0;
  double pitch_rate_radps = 0.0;
  Vec3 BottomCenter() const;
  /// A point fixed in the box frame (relative to the centre) in the world, and the world velocity of that point.
  Vec3 ToWorld(const Vec3& r_box) const;
  Vec3 PointVelocity(const Vec3& r_W_from_centre) const;
};

/// Sphere against a box of half extents h centred at c and turned by pitch (cos_p, sin_p) in the x-z plane.
/// `normal` points from the box to the sphere's centre (world), `delta` is the overlap, `arm` the contact point on
/// the box surface relative to c (world), `face` the face touched in the box frame (the order of kNumFaces).
struct BoxSphereHit {
  Vec3 normal = Vec3::Zero();
  Vec3 arm = Vec3::Zero();
  double delta = 0.0;
  int face = 0;
};
/// True if the sphere (centre x, radius r) touches the box; a centre inside the box leaves by its nearest face.
bool BoxSphereContact(const Vec3& c, const Vec3& h, double cos_p, double sin_p, const Vec3& x, double r,
                      BoxSphereHit* hit);

/// Faces in the plate frame: bottom (-z), top (+z), front (+x), back (-x), left (+y), right (-y).
constexpr int kNumFaces = 6;
/// Outward normal of a face in the box frame (the order of kNumFaces: bottom, top, front, back, left, right).
Vec3 PlateFaceNormal(int face);

/// Forces the grains exert on the plate in the last step, per face, split along the face normal and in its plane.
struct PlateLoads {
  PlateLoads() {
    normal.fill(Vec3::Zero());  // Eigen vectors do not zero themselves
    tangential.fill(Vec3::Zero());
  }
  std::array<Vec3, kNumFaces> normal;
  std::array<Vec3, kNumFaces> tangential;
  Vec3 total = Vec3::Zero();
  Vec3 moment = Vec3::Zero();  // about the plate's centre, world [N m]: contact forces' and rolling resistance's
  int contacts = 0;
};

/// The Verlet skin DemWorld picks, as a fraction of the largest radius: a twice thicker one halved the rebuilds but
/// made the list 30 % longer, and was slower. LAMMPS decks of the same run use it too.
constexpr double kDefaultSkinFraction = 0.3;

struct DemSettings {
  double dt_s = 1e-6;
  Vec3 gravity = Vec3(0.0, 0.0, -9.81);
  int threads = 1;
  double skin_m = 0.0;              // Verlet skin; 0 picks kDefaultSkinFraction x the largest radius
  double viscous_drag = 0.0;        // F = -drag m v on every grain [1/s] (bed preparation only)
  double overlap_tolerance = 0.05;  // initial overlap allowed, as a fraction of the smaller radius
};

class DemWorld {
 public:
  /// Throws InvalidArgument for an empty bed, dt <= 0, fewer than one thread, a grain outside the container, or
  /// two grains overlapping by more than overlap_tolerance (naming both).
  DemWorld(Particles particles, Container container, ContactModel grain_grain, ContactModel grain_wall,
           DemSettings settings);

  void SetPlate(const Plate& plate, const ContactModel& grain_plate);
  void RemovePlate();
  bool HasPlate() const { return plate_.has_value(); }
  const Plate& plate() const { return *plate_; }
  Plate& mutable_plate() { return *plate_; }
  const PlateLoads& plate_loads() const { return plate_loads_; }

  /// One velocity-Verlet step. Throws SimulationError naming step, particle and cause for a non-finite state
  /// or a grain that left the container.
  void Step();
  void Run(std::int64_t steps);

  const Particles& particles() const { return p_; }
  /// Direct access for preparation (reposition, zero velocities); call ResetNeighbors() after moving grains.
  Particles& mutable_particles() {
    ahead_ = false;  // the next step's drift, made ahead from the grains as they were, is void
    return p_;
  }
  void ResetNeighbors();
  const Container& container() const { return container_; }
  const DemSettings& settings() const { return settings_; }
  void SetGrainGrainModel(const ContactModel& m) { grain_grain_ = m; }
  void SetGrainWallModel(const ContactModel& m) { grain_wall_ = m; }
  void SetViscousDrag(double drag) { settings_.viscous_drag = drag; }
  void SetTimeStep(double dt_s);
  std::int64_t step_count() const { return step_; }
  double time_s() const { return static_cast<double>(step_) * settings_.dt_s; }

  /// A constant extra force on one grain (tests, probes) [N]; zero for all by default.
  void SetExternalForce(std::size_t i, const Vec3& force_N);
  /// Total force and torque on each grain in the last evaluation (contacts, gravity, drag, external).
  const std::vector<Vec3>& forces() const { return force_; }
  const std::vector<Vec3>& torques() const { return torque_; }

  /// Kinetic energy of the grains (translation + rotation) [J].
  double KineticEnergy() const;
  /// Gravitational potential energy of the grains relative to z = 0 [J].
  double PotentialEnergy() const;
  /// Elastic energy in the Hertz contacts (grain-grain and grain-wall) at the current positions [J].
  double NormalElasticEnergy() const;
  /// Neighbour-list entries and rebuilds so far (for benchmarks).
  std::size_t NeighborPairs() const { return nl_j_.size(); }
  /// Grain i's row of the list: its partners j > i in increasing order (for tests and diagnostics).
  std::vector<std::int32_t> NeighborsOf(std::int64_t i) const {
    return {nl_j_.begin() + nl_start_[i], nl_j_.begin() + nl_start_[i + 1]};
  }
  std::int64_t Rebuilds() const { return rebuilds_; }
  /// Bytes held per particle by the state, the neighbour list with its histories and the force buffers.
  double BytesPerParticle() const;

  /// The whole state: grains, laws, settings, plate, step count, the neighbour list with its contact histories and
  /// the last forces, so that a world read back steps bit-identically to one that was never written (a checkpoint).
  /// Only the build that wrote it reads it (each record carries its size).
  void Save(std::ostream& out) const;
  /// Throws std::runtime_error for a truncated stream or one written by another build.
  static DemWorld Load(std::istream& in);

 private:
  DemWorld(ContactModel grain_grain, ContactModel grain_wall);  // for Load: everything else is read
  /// Sizes the per-thread and per-grain scratch (after construction or Load).
  void AllocateScratch();
  void BuildNeighbors();
  struct Accum;
  /// One grain's state as the contact passes read it.
  struct GrainAt {
    Vec3 x, v, w;
    double r, m;
  };
  /// packed: pos_r_ and motion_ are already current (the drift packs them, in the step or at the end of the last one).
  /// The grain-grain, wall and plate passes per thread block, then the deterministic reduction; kick_s > 0 also kicks
  /// every grain's velocities by kick_s times its acceleration (the step's second half kick, in the same pass).
  void ComputeForces(bool packed = false, double kick_s = 0.0);
  /// Grain-grain contacts of rows [lo_i, hi_i) of the neighbour list, into one block's buffer (both partners).
  void GrainGrainPass(std::int64_t lo_i, std::int64_t hi_i, Accum* acc);
  /// Grain i against the container's walls (planes at rest, of infinite radius and mass), added to f_i and t_i.
  void WallContacts(std::int64_t i, const GrainAt& g, Vec3* f_i, Vec3* t_i);
  /// Grain i against the plate (cos_p, sin_p of its pitch), added to f_i and t_i; its force on the plate to loads.
  void PlateContact(std::int64_t i, const GrainAt& g, double cos_p, double sin_p, PlateLoads* loads, Vec3* f_i,
                    Vec3* t_i);
  /// Sums the blocks' buffers in block order (so the result does not depend on the threads' timing), adds gravity,
  /// drag and external forces, kicks by kick_s (> 0), and sums the blocks' plate loads.
  void ReduceForces(double kick_s);
  /// Lists, per block, the grains the wall and plate passes visit (see near_); a no-op while the list holds.
  void RefreshNearList();
  /// Grain i's position, velocities, radius and mass into the packed arrays the contact passes read.
  void Pack(std::int64_t i, const Vec3& x, const Vec3& v, const Vec3& w);
  /// Where a drifted grain may be (the container, an open top's ceiling) and the squared move that needs a rebuild.
  struct DriftLimits {
    Vec3 lo, hi;
    double moved2;
  };
  DriftLimits MakeDriftLimits() const;
  /// Grain i's first half kick and drift from its state and last forces, into the packed arrays only (the grain's
  /// own state takes them at the reduction). False if it left the container or is not finite; *far if it has moved
  /// half a skin since the last rebuild.
  bool KickDriftPack(std::int64_t i, const DriftLimits& l, bool* far);
  [[noreturn]] void ReportBadParticle(std::int64_t i) const;

  Particles p_;
  Container container_;
  ContactModel grain_grain_;
  ContactModel grain_wall_;
  std::optional<ContactModel> grain_plate_;
  DemSettings settings_;
  std::optional<Plate> plate_;
  PlateLoads plate_loads_;
  std::int64_t step_ = 0;
  std::int64_t rebuilds_ = 0;
  double max_radius_ = 0.0;
  bool first_build_ = true;

  // Half Verlet list in CSR form: the pairs (i, nl_j_[k]) for k in [nl_start_[i], nl_start_[i+1]), j > i.
  std::vector<std::int32_t> nl_start_;
  LargeArray<std::int32_t> nl_j_;
  LargeArray<ContactHistory> nl_hist_;
  LargeArray<std::uint8_t> nl_touch_;  // per entry: the pair touched in the last step (else its history is zero)
  std::vector<Vec3> x_at_build_;
  std::vector<std::int32_t> wall_slot_;  // per grain: its block in wall_hist_, -1 if it was not near a wall
  // Per-grain scratch of BuildNeighbors, reused from one rebuild to the next.
  std::vector<std::int32_t> scratch_cell_start_, scratch_cell_items_, scratch_row_count_;
  std::vector<std::int64_t> scratch_cell_index_;
  std::vector<ContactHistory> wall_hist_;   // NumWalls() per grain near a wall
  std::vector<ContactHistory> plate_hist_;  // one per grain
  std::vector<std::uint8_t> plate_touch_;   // per grain: touched the plate in the last step
  // Per block, ascending: the grains that can touch a wall (near one at the last rebuild) or the plate before the
  // list is refreshed, so the wall and plate passes skip the rest of the bed. A grain is near the plate if, at the
  // last rebuild, it was within its radius + half a skin + the plate's travel allowance of the plate's box as it
  // was at the refresh: until it has moved half a skin (a rebuild) or the box a travel allowance (a refresh), no
  // other grain can reach the box. Derived state: not saved, refreshed after a Load.
  std::vector<std::vector<std::int32_t>> near_;
  bool near_valid_ = false;
  Vec3 near_plate_center_ = Vec3::Zero(), near_plate_half_ = Vec3::Zero();
  double near_plate_pitch_ = 0.0;
  // Hot per-grain data packed for the pair loop (one or two cache lines per partner), refreshed every step.
  struct alignas(32) PosR {
    double x, y, z, r;
  };
  struct alignas(64) Motion {
    double v[3], w[3], m, pad;
  };
  struct Accum {
    double f[3], t[3];
  };
  LargeArray<PosR> pos_r_;
  LargeArray<Motion> motion_;
  // Per-block force/torque buffers, reduced in block order. Block b covers rows [block_lo_[b], block_lo_[b+1])
  // and writes partners up to block_hi_[b], so only that window is cleared and summed.
  std::vector<LargeArray<Accum>> acc_;
  std::vector<std::int64_t> block_lo_, block_hi_;
  std::vector<PlateLoads> plate_loads_thread_;
  std::vector<Vec3> force_, torque_;  // the reduced totals
  std::vector<Vec3> external_;        // empty unless SetExternalForce was called
  // The reduction that ends a step also makes the next step's first half kick and drift (one pass over the grains
  // instead of two): ahead_ says pos_r_ and motion_ hold them, drift_bad_ / drift_moved_ (per block) what they
  // found. Anything that changes the grains, the step or the forces between steps voids it; the next step then
  // drifts from the grains as before, with the same arithmetic, so results do not depend on which path ran.
  bool ahead_ = false;
  std::vector<std::int64_t> drift_bad_;
  std::vector<char> drift_moved_;
};

}  // namespace granular_hopper::dem
