#include "granular_hopper/dem/dem_world.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <numeric>

#include "granular_hopper/core/errors.h"
#include "parallel_blocks.h"

namespace granular_hopper::dem {

using core::FormatNumber;
using core::Interval;
using core::InvalidArgument;
using core::RequireIn;
using core::SimulationError;

namespace {

using internal::ForEachBlock;
using internal::ForEachRange;

// Grain-grain contacts are evaluated in batches: the touching pairs of a run of rows are gathered into arrays
// (one per quantity), the law runs over the arrays in vector registers, and the results are scattered back. The
// batch stays in L1/L2 cache.
constexpr int kBatch = 128;
// A step's cost of a grain's own work (walls, plate, integration) and of a touching pair, in units of one list
// entry's distance check (rough: the pair law is about as dear as the check and the gather together).
constexpr std::int64_t kGrainCost = 2, kTouchingCost = 2;
struct PairBatch {
  std::int32_t k[kBatch], i[kBatch], j[kBatch];  // list entry and the two grains
  std::int32_t open[kBatch];                     // entries of pairs that do not touch (their history is cleared)
  // In: separation x_i - x_j, radii, masses, velocities, angular velocities, histories (updated in place).
  alignas(64) double dx[kBatch], dy[kBatch], dz[kBatch], ri[kBatch], rj[kBatch], mi[kBatch], mj[kBatch];
  alignas(64) double vi[3][kBatch], vj[3][kBatch], wi[3][kBatch], wj[3][kBatch], ht[3][kBatch], hr[3][kBatch];
  // Out: force on i (j gets the opposite) and the torques on i and on j.
  alignas(64) double f[3][kBatch], ti[3][kBatch], tj[3][kBatch];
};

template <bool kRolling>
[[gnu::always_inline]] inline void PairLaw(const ContactModel& model, double dt, int count, PairBatch& b) {
  const ContactModel m = model;  // a local copy: the stores into the batch cannot alias the coefficients
#pragma GCC ivdep
  for (int c = 0; c < count; ++c) {
    const double r = std::sqrt(b.dx[c] * b.dx[c] + b.dy[c] * b.dy[c] + b.dz[c] * b.dz[c]);
    const double inv_r = 1.0 / r;
    const double n[3] = {b.dx[c] * inv_r, b.dy[c] * inv_r, b.dz[c] * inv_r};
    const double ri = b.ri[c], rj = b.rj[c], rsum = ri + rj;
    // v_rel = v_i - v_j - (r_i w_i + r_j w_j) x n;  w_rel = w_i - w_j
    double rw[3], v_rel[3], w_rel[3];
    for (int a = 0; a < 3; ++a) rw[a] = ri * b.wi[a][c] + rj * b.wj[a][c];
    v_rel[0] = b.vi[0][c] - b.vj[0][c] - (rw[1] * n[2] - rw[2] * n[1]);
    v_rel[1] = b.vi[1][c] - b.vj[1][c] - (rw[2] * n[0] - rw[0] * n[2]);
    v_rel[2] = b.vi[2][c] - b.vj[2][c] - (rw[0] * n[1] - rw[1] * n[0]);
    for (int a = 0; a < 3; ++a) w_rel[a] = b.wi[a][c] - b.wj[a][c];
    double ht[3] = {b.ht[0][c], b.ht[1][c], b.ht[2][c]}, hr[3] = {b.hr[0][c], b.hr[1][c], b.hr[2][c]};
    double f_i[3], f_t[3], f_n, t_roll[3];
    ContactLaw<kRolling>(m, dt, n, rsum - r, ri * rj / rsum, b.mi[c] * b.mj[c] / (b.mi[c] + b.mj[c]), v_rel, w_rel, ht,
                         hr, f_i, f_t, f_n, t_roll);
    // Tangential torques: -r_i n x F_t on i, -r_j n x F_t on j; the rolling torque is equal and opposite.
    const double nxft[3] = {n[1] * f_t[2] - n[2] * f_t[1], n[2] * f_t[0] - n[0] * f_t[2],
                            n[0] * f_t[1] - n[1] * f_t[0]};
    for (int a = 0; a < 3; ++a) {
      b.ht[a][c] = ht[a];
      b.hr[a][c] = hr[a];
      b.f[a][c] = f_i[a];
      b.ti[a][c] = -ri * nxft[a] + t_roll[a];
      b.tj[a][c] = -rj * nxft[a] - t_roll[a];
    }
  }
}

// Built for this machine's vector width at load time (AVX-512, AVX2 + FMA, or the baseline), so a generic
// build still uses the wide units. One machine always runs the same clone: results stay bit-identical there.
__attribute__((target_clones("default", "arch=x86-64-v3", "arch=x86-64-v4"))) void RunPairLaw(const ContactModel& m,
                                                                                              double dt, int count,
                                                                                              PairBatch& b) {
  if (m.k_roll > 0.0) {
    PairLaw<true>(m, dt, count, b);
  } else {
    PairLaw<false>(m, dt, count, b);
  }
}

std::string Vec(const Vec3& v) {
  return "(" + FormatNumber(v.x()) + ", " + FormatNumber(v.y()) + ", " + FormatNumber(v.z()) + ")";
}
}  // namespace

// Outward normals of the faces in the box frame, in the order of kNumFaces.
static const Vec3 kFaceNormals[kNumFaces] = {Vec3(0, 0, -1), Vec3(0, 0, 1), Vec3(1, 0, 0),
                                             Vec3(-1, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0)};

Vec3 PlateFaceNormal(int face) { return kFaceNormals[face]; }

Vec3 Plate::ToWorld(const Vec3& r) const { return TurnXZ(std::cos(pitch_rad), std::sin(pitch_rad), r); }

Vec3 Plate::BottomCenter() const { return center + ToWorld(Vec3(0.0, 0.0, -half_extents.z())); }

Vec3 Plate::PointVelocity(const Vec3& r) const {
  // Turning nose up at rate w is an angular velocity of -w about +y.
  return velocity + pitch_rate_radps * Vec3(-r.z(), 0.0, r.x());
}

bool BoxSphereContact(const Vec3& c, const Vec3& h, double cos_p, double sin_p, const Vec3& x, double r,
                      BoxSphereHit* hit) {
  const Vec3 d_W = x - c;
  const double reach = h.norm() + r;
  if (d_W.squaredNorm() >= reach * reach) return false;  // beyond the box's bounding sphere: most grains
  // Into the box frame (the transpose of the pitch rotation).
  const Vec3 l = TurnXZ(cos_p, -sin_p, d_W);
  const Vec3 q = l.cwiseMax(-h).cwiseMin(h);  // closest point of the box
  const Vec3 d = l - q;
  const double dist2 = d.squaredNorm();
  if (dist2 >= r * r) return false;
  Vec3 n;
  double dist;
  Vec3 on_surface = q;
  if (dist2 > 0.0) {
    dist = std::sqrt(dist2);
    n = d / dist;
  } else {
    // Centre inside the box: out through the face of least penetration.
    double best = std::numeric_limits<double>::infinity();
    int axis = 0, side = 1;
    for (int a = 0; a < 3; ++a) {
      for (int s = -1; s <= 1; s += 2) {
        const double depth = s > 0 ? h[a] - l[a] : l[a] + h[a];
        if (depth < best) {
          best = depth;
          axis = a;
          side = s;
        }
      }
    }
    n = Vec3::Zero();
    n[axis] = side;
    on_surface[axis] = side * h[axis];
    dist = -best;
  }
  // The face: the dominant direction of the normal, in the box frame.
  int a = 0;
  for (int b = 1; b < 3; ++b) {
    if (std::abs(n[b]) > std::abs(n[a])) a = b;
  }
  hit->face = a == 2 ? (n[a] < 0 ? 0 : 1) : a == 0 ? (n[a] > 0 ? 2 : 3) : (n[a] > 0 ? 4 : 5);
  hit->normal = TurnXZ(cos_p, sin_p, n);
  hit->arm = TurnXZ(cos_p, sin_p, on_surface);
  hit->delta = r - dist;
  return true;
}

void Particles::Add(const Vec3& position, double radius_m, double density_kg_m3) {
  RequireIn("particle radius", radius_m, Interval::Positive(), "m");
  RequireIn("particle density", density_kg_m3, Interval::Positive(), "kg/m^3");
  const double m = density_kg_m3 * SphereVolume(radius_m);
  x.push_back(position);
  v.push_back(Vec3::Zero());
  w.push_back(Vec3::Zero());
  radius.push_back(radius_m);
  mass.push_back(m);
  inv_mass.push_back(1.0 / m);
  inv_inertia.push_back(1.0 / (0.4 * m * radius_m * radius_m));
}

void Particles::Reserve(std::size_t n) {
  x.reserve(n);
  v.reserve(n);
  w.reserve(n);
  radius.reserve(n);
  mass.reserve(n);
  inv_mass.reserve(n);
  inv_inertia.reserve(n);
}

DemWorld::DemWorld(Particles particles, Container container, ContactModel grain_grain, ContactModel grain_wall,
                   DemSettings settings)
    : p_(std::move(particles)),
      container_(container),
      grain_grain_(std::move(grain_grain)),
      grain_wall_(std::move(grain_wall)),
      settings_(settings) {
  if (p_.size() == 0) throw InvalidArgument("DemWorld: the bed has no particles");
  if (p_.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
    throw InvalidArgument("DemWorld: " + std::to_string(p_.size()) + " particles; at most 2^31 - 1");
  }
  RequireIn("DEM time step dt", settings_.dt_s, Interval::Positive(), "s");
  RequireIn("DEM threads", settings_.threads, Interval::Closed(1, 1024));
  RequireIn("DEM viscous drag", settings_.viscous_drag, Interval::NonNegative(), "1/s");
  RequireIn("DEM overlap tolerance", settings_.overlap_tolerance, Interval::Closed(0.0, 1.0));
  for (int a = 0; a < 3; ++a) {
    if (!(container_.hi[a] > container_.lo[a])) {
      throw InvalidArgument("DemWorld: container " + Vec(container_.lo) + " to " + Vec(container_.hi) +
                            " m is empty along axis " + std::to_string(a));
    }
  }
  max_radius_ = *std::max_element(p_.radius.begin(), p_.radius.end());
  RequireIn("DEM skin", settings_.skin_m, Interval::NonNegative(), "m");
  if (settings_.skin_m == 0.0) settings_.skin_m = kDefaultSkinFraction * max_radius_;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const Vec3& x = p_.x[i];
    const bool inside = x.x() > container_.lo.x() && x.x() < container_.hi.x() && x.y() > container_.lo.y() &&
                        x.y() < container_.hi.y() && x.z() > container_.lo.z() &&
                        (!container_.has_lid || x.z() < container_.hi.z());
    if (!inside || !x.allFinite()) {
      throw InvalidArgument("DemWorld: particle " + std::to_string(i) + " at " + Vec(x) +
                            " m is outside the container " + Vec(container_.lo) + " to " + Vec(container_.hi) + " m");
    }
  }
  AllocateScratch();
  force_.assign(p_.size(), Vec3::Zero());
  torque_.assign(p_.size(), Vec3::Zero());
  BuildNeighbors();
  ComputeForces();
}

void DemWorld::AllocateScratch() {
  const int nt = settings_.threads;
  acc_.assign(nt, LargeArray<Accum>(p_.size()));
  pos_r_.resize(p_.size());
  motion_.resize(p_.size());
  plate_loads_thread_.assign(nt, PlateLoads{});
  near_valid_ = false;
  ahead_ = false;
  drift_bad_.assign(nt, -1);
  drift_moved_.assign(nt, 0);
}

void DemWorld::SetExternalForce(std::size_t i, const Vec3& force_N) {
  if (i >= p_.size()) throw InvalidArgument("SetExternalForce: no particle " + std::to_string(i));
  if (external_.empty()) external_.assign(p_.size(), Vec3::Zero());
  external_[i] = force_N;
}

void DemWorld::SetTimeStep(double dt_s) {
  RequireIn("DEM time step dt", dt_s, Interval::Positive(), "s");
  settings_.dt_s = dt_s;
  ahead_ = false;
}

void DemWorld::SetPlate(const Plate& plate, const ContactModel& grain_plate) {
  RequireIn("plate mass", plate.mass_kg, Interval::Positive(), "kg");
  for (int a = 0; a < 3; ++a) RequireIn("plate half extent", plate.half_extents[a], Interval::Positive(), "m");
  RequireIn("plate axis length", plate.axis.norm(), Interval::Closed(1.0 - 1e-9, 1.0 + 1e-9));
  if (!plate.kinematic && (plate.pitch_rad != 0.0 || plate.pitch_rate_radps != 0.0)) {
    throw InvalidArgument("DemWorld: a driven plate does not turn: pitch " + FormatNumber(plate.pitch_rad) +
                          " rad and pitch rate " + FormatNumber(plate.pitch_rate_radps) +
                          " rad/s; expected 0 (or a kinematic plate)");
  }
  if (!(plate.center.allFinite() && plate.velocity.allFinite() && std::isfinite(plate.pitch_rad) &&
        std::isfinite(plate.pitch_rate_radps))) {
    throw InvalidArgument("DemWorld: the plate's pose or velocity is not finite");
  }
  plate_ = plate;
  grain_plate_ = grain_plate;
  plate_hist_.assign(p_.size(), ContactHistory{});
  plate_touch_.assign(p_.size(), 0);
  near_valid_ = false;
  ComputeForces();
}

void DemWorld::RemovePlate() {
  plate_.reset();
  grain_plate_.reset();
  plate_hist_.clear();
  plate_touch_.clear();
  plate_loads_ = PlateLoads{};
  near_valid_ = false;
}

void DemWorld::ResetNeighbors() {
  for (auto& h : wall_hist_) h.Clear();
  for (auto& h : plate_hist_) h.Clear();
  std::fill(plate_touch_.begin(), plate_touch_.end(), 0);
  nl_hist_.clear();
  nl_touch_.clear();
  nl_start_.clear();
  nl_j_.clear();
  BuildNeighbors();
  ComputeForces();
}

void DemWorld::BuildNeighbors() {
  const std::int32_t n = static_cast<std::int32_t>(p_.size());
  const double cell = 2.0 * max_radius_ + settings_.skin_m;
  Vec3 lo = p_.x[0], hi = p_.x[0];
  for (std::int32_t i = 1; i < n; ++i) {
    lo = lo.cwiseMin(p_.x[i]);
    hi = hi.cwiseMax(p_.x[i]);
  }
  std::array<int, 3> dims;
  for (int a = 0; a < 3; ++a) dims[a] = std::max(1, static_cast<int>((hi[a] - lo[a]) / cell) + 1);
  const std::int64_t ncell = static_cast<std::int64_t>(dims[0]) * dims[1] * dims[2];
  auto cell_of = [&](const Vec3& x) {
    std::array<int, 3> c;
    for (int a = 0; a < 3; ++a) c[a] = std::min(dims[a] - 1, std::max(0, static_cast<int>((x[a] - lo[a]) / cell)));
    return c;
  };
  // Counting sort of grains into cells, keeping index order inside a cell. The search reads the grains' positions
  // from a copy in cell order: the three cells of a row along x are one contiguous run of it, so a grain's 27
  // neighbour cells are 9 runs read front to back instead of ~40 grains gathered from all over memory.
  // The cell arrays are members, reused from one rebuild to the next.
  std::vector<std::int32_t>& cell_start = scratch_cell_start_;
  std::vector<std::int32_t>& cell_items = scratch_cell_items_;
  std::vector<std::int64_t>& cell_index = scratch_cell_index_;
  cell_start.assign(ncell + 1, 0);
  cell_items.resize(n);
  cell_index.resize(n);
  for (std::int32_t i = 0; i < n; ++i) {
    const auto c = cell_of(p_.x[i]);
    cell_index[i] = (static_cast<std::int64_t>(c[2]) * dims[1] + c[1]) * dims[0] + c[0];
    ++cell_start[cell_index[i] + 1];
  }
  std::partial_sum(cell_start.begin(), cell_start.end(), cell_start.begin());
  {
    std::vector<std::int32_t> fill(cell_start.begin(), cell_start.end() - 1);
    for (std::int32_t i = 0; i < n; ++i) cell_items[fill[cell_index[i]]++] = i;
  }
  LargeArray<PosR> cell_pos(n);
  ForEachBlock(settings_.threads, n, [&](int, std::int64_t lo_k, std::int64_t hi_k) {
    for (std::int64_t k = lo_k; k < hi_k; ++k) {
      const std::int32_t j = cell_items[k];
      cell_pos[k] = PosR{p_.x[j].x(), p_.x[j].y(), p_.x[j].z(), p_.radius[j]};
    }
  });

  // Rows are found in parallel, each block's partners staged in its own vector; once the row starts are known
  // every block writes its rows (partners, carried-over histories) straight into the new list. The staging is
  // freed at the end, so the list is held once between rebuilds.
  const int nt = settings_.threads;
  std::vector<std::int32_t> new_start(n + 1, 0);
  std::vector<LargeArray<std::int32_t>> rows_j(nt);
  std::vector<std::int32_t>& row_count = scratch_row_count_;
  row_count.assign(n, 0);
  const double skin = settings_.skin_m;
  const double tol = settings_.overlap_tolerance;
  const bool check_overlap = first_build_;
  std::vector<std::string> overlap_error(nt);
  std::vector<std::size_t> staged_count(nt, 0);
  // What a row costs a step, in list entries, for the blocks' balance (prefix-summed below).
  LargeArray<std::int64_t> row_cost(n + 1, 0);
  ForEachBlock(nt, n, [&](int tid, std::int64_t lo_i, std::int64_t hi_i) {
    // Written through a raw pointer, grown (rarely) by doubling: about the old list's share to start with.
    LargeArray<std::int32_t>& out = rows_j[tid];
    out.resize(nl_j_.size() / static_cast<std::size_t>(nt) + static_cast<std::size_t>(n / nt) + 64);
    std::size_t used = 0;
    const PosR* cp = cell_pos.data();
    const std::int32_t* items = cell_items.data();
    const std::int32_t* starts = cell_start.data();
    const std::int64_t* index = cell_index.data();
    const std::int64_t dx_cells = dims[0], dxy_cells = static_cast<std::int64_t>(dims[0]) * dims[1];
    std::array<std::int32_t, 9> run_begin, run_end;
    for (std::int32_t i = static_cast<std::int32_t>(lo_i); i < hi_i; ++i) {
      const std::int64_t ci = index[i];
      const int cx = static_cast<int>(ci % dims[0]);
      const int cy = static_cast<int>((ci / dims[0]) % dims[1]);
      const int cz = static_cast<int>(ci / dxy_cells);
      const int x0 = std::max(cx - 1, 0), x1 = std::min(cx + 1, dims[0] - 1);
      int runs = 0;
      std::size_t candidates = 0;
      for (int z = std::max(cz - 1, 0); z <= std::min(cz + 1, dims[2] - 1); ++z) {
        for (int y = std::max(cy - 1, 0); y <= std::min(cy + 1, dims[1] - 1); ++y) {
          const std::int64_t row = z * dxy_cells + y * dx_cells;
          run_begin[runs] = starts[row + x0];
          run_end[runs] = starts[row + x1 + 1];
          candidates += static_cast<std::size_t>(run_end[runs] - run_begin[runs]);
          ++runs;
        }
      }
      if (used + candidates > out.size()) out.resize(2 * (used + candidates));
      std::int32_t* row_out = out.data() + used;
      int m = 0, touching = 0;
      const double xi = p_.x[i].x(), yi = p_.x[i].y(), zi = p_.x[i].z(), ri = p_.radius[i];
      for (int r = 0; r < runs; ++r) {
        for (std::int32_t k = run_begin[r]; k < run_end[r]; ++k) {
          const std::int32_t j = items[k];
          const PosR& pj = cp[k];
          const double ddx = xi - pj.x, ddy = yi - pj.y, ddz = zi - pj.z;
          const double cut = ri + pj.r + skin;
          // Whether a candidate is a partner is a coin flip to the CPU: each is written, the count moves for
          // partners only.
          const double d2 = ddx * ddx + ddy * ddy + ddz * ddz;
          const bool partner = (j > i) & (d2 < cut * cut);
          row_out[m] = j;
          m += partner;
          touching += partner & (d2 < (ri + pj.r) * (ri + pj.r));
        }
      }
      // Rows are a few entries long: insertion sort.
      for (int q = 1; q < m; ++q) {
        const std::int32_t v = row_out[q];
        int t = q;
        for (; t > 0 && row_out[t - 1] > v; --t) row_out[t] = row_out[t - 1];
        row_out[t] = v;
      }
      if (check_overlap) {
        for (int q = 0; q < m; ++q) {
          const std::int32_t j = row_out[q];
          const double overlap = ri + p_.radius[j] - (p_.x[i] - p_.x[j]).norm();
          if (overlap > tol * std::min(ri, p_.radius[j]) && overlap_error[tid].empty()) {
            overlap_error[tid] = "DemWorld: particles " + std::to_string(i) + " and " + std::to_string(j) +
                                 " overlap by " + FormatNumber(overlap) + " m at the start, more than " +
                                 FormatNumber(tol) + " of the smaller radius";
          }
        }
      }
      used += static_cast<std::size_t>(m);
      row_count[i] = m;
      row_cost[i + 1] = kGrainCost + m + kTouchingCost * touching;
    }
    staged_count[tid] = used;
  });
  for (const std::string& e : overlap_error) {
    if (!e.empty()) throw InvalidArgument(e);
  }
  for (std::int32_t i = 0; i < n; ++i) new_start[i + 1] = new_start[i] + row_count[i];
  LargeArray<std::int32_t> new_j(new_start[n]);
  LargeArray<ContactHistory> new_h(new_start[n]);
  LargeArray<std::uint8_t> new_t(new_start[n]);
  // The same blocks again: block t's rows begin at its first grain's row start.
  ForEachBlock(nt, n, [&](int tid, std::int64_t lo_i, std::int64_t hi_i) {
    const LargeArray<std::int32_t>& staged = rows_j[tid];
    std::copy(staged.begin(), staged.begin() + static_cast<std::ptrdiff_t>(staged_count[tid]),
              new_j.begin() + new_start[lo_i]);
    LargeArray<std::int32_t>().swap(rows_j[tid]);
    for (std::int64_t i = lo_i; i < hi_i; ++i) {
      // Carry the histories over from the old row (both rows are sorted by j).
      std::int32_t old_k = 0, old_end = 0;
      if (!nl_start_.empty()) {
        old_k = nl_start_[i];
        old_end = nl_start_[i + 1];
      }
      for (std::int32_t k = new_start[i]; k < new_start[i + 1]; ++k) {
        const std::int32_t j = new_j[k];
        while (old_k < old_end && nl_j_[old_k] < j) ++old_k;
        const bool kept = old_k < old_end && nl_j_[old_k] == j;
        if (kept) new_h[k] = nl_hist_[old_k];
        // A pair whose history is zero needs no clearing when it opens; the pair loop keeps the flags current.
        new_t[k] = kept && nl_touch_[old_k];
      }
    }
  });
  nl_start_.swap(new_start);
  nl_j_.swap(new_j);
  nl_hist_.swap(new_h);
  nl_touch_.swap(new_t);
  block_lo_.assign(nt + 1, 0);
  block_hi_.assign(nt, 0);
  // Blocks of about equal cost. A touching pair costs the law on top of the distance check, and deep grains touch
  // more of their list than those near the surface. The cost is what the grains touch at the rebuild, so the
  // blocks (and with them the order forces are summed in) depend on the state alone.
  std::partial_sum(row_cost.begin(), row_cost.end(), row_cost.begin());
  block_lo_[nt] = n;
  for (int b = 1; b < nt; ++b) {
    const std::int64_t target = row_cost[n] * b / nt;
    block_lo_[b] = std::upper_bound(row_cost.begin(), row_cost.end(), target) - row_cost.begin() - 1;
    block_lo_[b] = std::max(block_lo_[b], block_lo_[b - 1]);
  }
  for (int b = 0; b < nt; ++b) {
    std::int64_t hi = block_lo_[b + 1];
    for (std::int64_t k = nl_start_[block_lo_[b]]; k < nl_start_[block_lo_[b + 1]]; ++k) {
      hi = std::max<std::int64_t>(hi, nl_j_[k] + 1);
    }
    block_hi_[b] = hi;
  }
  x_at_build_ = p_.x;
  // Wall histories only for grains within a skin of a wall (until the next rebuild no other grain can reach
  // one), carried over from their old slots.
  const int nw = container_.NumWalls();
  std::vector<std::int32_t> new_slot(n, -1);
  std::vector<ContactHistory> new_wall_hist;
  for (std::int32_t i = 0; i < n; ++i) {
    const Vec3& x = p_.x[i];
    const double reach = p_.radius[i] + skin;
    bool near = x.x() - container_.lo.x() < reach || container_.hi.x() - x.x() < reach ||
                x.y() - container_.lo.y() < reach || container_.hi.y() - x.y() < reach ||
                x.z() - container_.lo.z() < reach;
    if (container_.has_lid) near = near || container_.hi.z() - x.z() < reach;
    if (!near) continue;
    new_slot[i] = static_cast<std::int32_t>(new_wall_hist.size() / nw);
    const std::int32_t old = wall_slot_.empty() ? -1 : wall_slot_[i];
    for (int w = 0; w < nw; ++w) new_wall_hist.push_back(old >= 0 ? wall_hist_[old * nw + w] : ContactHistory{});
  }
  wall_slot_.swap(new_slot);
  wall_hist_.swap(new_wall_hist);
  first_build_ = false;
  near_valid_ = false;
  ++rebuilds_;
}

void DemWorld::RefreshNearList() {
  const bool has_plate = plate_.has_value();
  // How far the plate's box may move before the list is refreshed: a few grain radii, so a refresh comes every
  // few hundred steps of a fast plate and the list stays a thin shell around the box.
  const double travel = 2.0 * max_radius_ + settings_.skin_m;
  if (near_valid_) {
    if (!has_plate) return;
    const Plate& pl = *plate_;
    const double moved =
        (pl.center - near_plate_center_).norm() + pl.half_extents.norm() * std::abs(pl.pitch_rad - near_plate_pitch_);
    if (moved <= travel && pl.half_extents == near_plate_half_) return;
  }
  const int blocks = static_cast<int>(block_lo_.size()) - 1;
  near_.resize(static_cast<std::size_t>(blocks));
  const double half_skin = 0.5 * settings_.skin_m;
  const Vec3 c = has_plate ? plate_->center : Vec3::Zero();
  const Vec3 h = has_plate ? plate_->half_extents : Vec3::Zero();
  const double cos_p = has_plate ? std::cos(plate_->pitch_rad) : 1.0;
  const double sin_p = has_plate ? std::sin(plate_->pitch_rad) : 0.0;
  ForEachRange(block_lo_, [&](int b, std::int64_t lo_i, std::int64_t hi_i) {
    std::vector<std::int32_t>& list = near_[static_cast<std::size_t>(b)];
    list.clear();
    for (std::int64_t i = lo_i; i < hi_i; ++i) {
      bool near = wall_slot_[i] >= 0;
      if (has_plate) {
        const double margin = p_.radius[i] + half_skin + travel;
        const Vec3 l = TurnXZ(cos_p, -sin_p, x_at_build_[i] - c);
        const bool by_plate =
            std::abs(l.x()) < h.x() + margin && std::abs(l.y()) < h.y() + margin && std::abs(l.z()) < h.z() + margin;
        near = near || by_plate;
        // A grain leaving the list cannot be touching the plate now: what it kept of a contact goes.
        if (!by_plate && plate_touch_[i]) {
          plate_hist_[i].Clear();
          plate_touch_[i] = 0;
        }
      }
      if (near) list.push_back(static_cast<std::int32_t>(i));
    }
  });
  if (has_plate) {
    near_plate_center_ = plate_->center;
    near_plate_half_ = plate_->half_extents;
    near_plate_pitch_ = plate_->pitch_rad;
  }
  near_valid_ = true;
}

void DemWorld::Pack(std::int64_t i, const Vec3& x, const Vec3& v, const Vec3& w) {
  pos_r_[i] = PosR{x.x(), x.y(), x.z(), p_.radius[i]};
  Motion& m = motion_[i];
  for (int a = 0; a < 3; ++a) {
    m.v[a] = v[a];
    m.w[a] = w[a];
  }
  m.m = p_.mass[i];
}

void DemWorld::ComputeForces(bool packed, double kick_s) {
  const std::int64_t n = static_cast<std::int64_t>(p_.size());
  const int nt = settings_.threads;
  const bool has_plate = plate_.has_value();
  const double cos_p = has_plate ? std::cos(plate_->pitch_rad) : 1.0;
  const double sin_p = has_plate ? std::sin(plate_->pitch_rad) : 0.0;

  if (!packed) {
    ForEachBlock(nt, n, [&](int, std::int64_t lo, std::int64_t hi) {
      for (std::int64_t i = lo; i < hi; ++i) Pack(i, p_.x[i], p_.v[i], p_.w[i]);
    });
  }

  RefreshNearList();
  // Block b writes only its own buffer (for i and for the partners j), so no two threads touch one vector.
  ForEachRange(block_lo_, [&](int tid, std::int64_t lo_i, std::int64_t hi_i) {
    Accum* acc = acc_[tid].data();
    std::fill(acc + block_lo_[tid], acc + block_hi_[tid], Accum{});
    PlateLoads& loads = plate_loads_thread_[tid];
    loads = PlateLoads{};
    GrainGrainPass(lo_i, hi_i, acc);
    for (const std::int32_t i : near_[static_cast<std::size_t>(tid)]) {
      const PosR& pr = pos_r_[i];
      const Motion& mo = motion_[i];
      const GrainAt g{Vec3(pr.x, pr.y, pr.z), Vec3(mo.v[0], mo.v[1], mo.v[2]), Vec3(mo.w[0], mo.w[1], mo.w[2]), pr.r,
                      mo.m};
      // Walls, then the plate, summed per grain before it joins the buffer.
      Vec3 f_i = Vec3::Zero(), t_i = Vec3::Zero();
      WallContacts(i, g, &f_i, &t_i);
      if (has_plate) PlateContact(i, g, cos_p, sin_p, &loads, &f_i, &t_i);
      for (int a = 0; a < 3; ++a) {
        acc[i].f[a] += f_i[a];
        acc[i].t[a] += t_i[a];
      }
    }
  });
  ReduceForces(kick_s);
}

void DemWorld::GrainGrainPass(std::int64_t lo_i, std::int64_t hi_i, Accum* acc) {
  const double dt = settings_.dt_s;
  // A batch at a time: the law runs over arrays of pairs.
  PairBatch b;  // on the stack: ~40 KB, no initialisation needed
  int nc = 0, no = 0;
  auto flush = [&]() {
    for (int q = 0; q < no; ++q) nl_hist_[b.open[q]].Clear();
    for (int q = 0; q < nc; ++q) {
      const PosR& pi = pos_r_[b.i[q]];
      const PosR& pj = pos_r_[b.j[q]];
      const Motion& mi = motion_[b.i[q]];
      const Motion& mj = motion_[b.j[q]];
      const ContactHistory& h = nl_hist_[b.k[q]];
      b.dx[q] = pi.x - pj.x;
      b.dy[q] = pi.y - pj.y;
      b.dz[q] = pi.z - pj.z;
      b.ri[q] = pi.r;
      b.rj[q] = pj.r;
      b.mi[q] = mi.m;
      b.mj[q] = mj.m;
      for (int a = 0; a < 3; ++a) {
        b.vi[a][q] = mi.v[a];
        b.vj[a][q] = mj.v[a];
        b.wi[a][q] = mi.w[a];
        b.wj[a][q] = mj.w[a];
        b.ht[a][q] = h.tangential[a];
        b.hr[a][q] = h.rolling[a];
      }
    }
    RunPairLaw(grain_grain_, dt, nc, b);
    for (int q = 0; q < nc; ++q) {
      ContactHistory& h = nl_hist_[b.k[q]];
      Accum& ai = acc[b.i[q]];
      Accum& aj = acc[b.j[q]];
      for (int a = 0; a < 3; ++a) {
        h.tangential[a] = b.ht[a][q];
        h.rolling[a] = b.hr[a][q];
        ai.f[a] += b.f[a][q];
        ai.t[a] += b.ti[a][q];
        aj.f[a] -= b.f[a][q];
        aj.t[a] += b.tj[a][q];
      }
    }
    nc = no = 0;
  };
  // Partners are scattered over a few megabytes: ask for their data well before it is read (the list entry
  // kAhead places on for positions; for a touching pair, its motion and force buffer before the batch runs).
  constexpr std::int32_t kAhead = 16;
  const std::int32_t last_k = nl_start_[hi_i] - 1;
  std::uint8_t* touched = nl_touch_.data();
  for (std::int64_t i = lo_i; i < hi_i; ++i) {
    const PosR pi = pos_r_[i];
    for (std::int32_t k = nl_start_[i]; k < nl_start_[i + 1]; ++k) {
      const std::int32_t j = nl_j_[k];
      __builtin_prefetch(&pos_r_[nl_j_[std::min(k + kAhead, last_k)]]);
      __builtin_prefetch(&motion_[j]);
      __builtin_prefetch(&acc[j], 1);
      const PosR& pj = pos_r_[j];
      const double dx = pi.x - pj.x, dy = pi.y - pj.y, dz = pi.z - pj.z;
      const double rsum = pi.r + pj.r;
      // Branch-free sorting into touching and open pairs (whether a pair touches is a coin flip to the CPU).
      const bool touch = dx * dx + dy * dy + dz * dz < rsum * rsum;
      // Only a pair that touched last step and no longer does has a history to clear.
      const bool was = touched[k];
      touched[k] = touch;
      b.k[nc] = k;
      b.i[nc] = static_cast<std::int32_t>(i);
      b.j[nc] = j;
      b.open[no] = k;
      nc += touch;
      no += was && !touch;
      if (nc == kBatch || no == kBatch) flush();
    }
  }
  flush();
}

void DemWorld::WallContacts(std::int64_t i, const GrainAt& g, Vec3* f_i, Vec3* t_i) {
  // Only grains that were within a skin of a wall at the last rebuild can touch one now.
  const std::int32_t slot = wall_slot_[i];
  if (slot < 0) return;
  const Container& box = container_;
  const int nw = box.NumWalls();
  ContactInput c;
  ContactOutput o;
  for (int w = 0; w < nw; ++w) {
    // Planes with inward normals, in order: x min, x max, y min, y max, the floor (and the lid).
    const int axis = w < 2 ? 0 : (w < 4 ? 1 : 2);
    const bool low = (w % 2) == 0;
    const double gap = low ? g.x[axis] - box.lo[axis] : box.hi[axis] - g.x[axis];
    ContactHistory& h = wall_hist_[slot * nw + w];
    if (gap >= g.r) {
      h.Clear();
      continue;
    }
    c.n = Vec3::Zero();
    c.n[axis] = low ? 1.0 : -1.0;
    c.delta = g.r - gap;
    c.R_eff = g.r;
    c.m_eff = g.m;
    c.v_rel = g.v - (g.r * g.w).cross(c.n);
    c.w_rel = g.w;
    EvaluateContact(grain_wall_, c, settings_.dt_s, h, o);
    *f_i += o.force_i;
    *t_i += -g.r * c.n.cross(o.tangential) + o.roll_torque_i;
  }
}

void DemWorld::PlateContact(std::int64_t i, const GrainAt& g, double cos_p, double sin_p, PlateLoads* loads, Vec3* f_i,
                            Vec3* t_i) {
  const Plate& plate = *plate_;
  ContactHistory& h = plate_hist_[i];
  BoxSphereHit hit;
  if (!BoxSphereContact(plate.center, plate.half_extents, cos_p, sin_p, g.x, g.r, &hit)) {
    // Almost every grain, every step: only one that just left the plate has a history to clear.
    if (plate_touch_[i]) {
      h.Clear();
      plate_touch_[i] = 0;
    }
    return;
  }
  plate_touch_[i] = 1;
  ContactInput c;
  ContactOutput o;
  c.n = hit.normal;
  c.delta = hit.delta;
  c.R_eff = g.r;
  c.m_eff = g.m * plate.mass_kg / (g.m + plate.mass_kg);
  c.v_rel = g.v - plate.PointVelocity(hit.arm) - (g.r * g.w).cross(c.n);
  c.w_rel = g.w + Vec3(0.0, plate.pitch_rate_radps, 0.0);  // the box turns at -pitch rate about +y
  EvaluateContact(*grain_plate_, c, settings_.dt_s, h, o);
  *f_i += o.force_i;
  *t_i += -g.r * c.n.cross(o.tangential) + o.roll_torque_i;
  const Vec3 on_plate = -o.force_i;
  const Vec3 face_normal = TurnXZ(cos_p, sin_p, kFaceNormals[hit.face]);
  const Vec3 fn = on_plate.dot(face_normal) * face_normal;
  loads->normal[hit.face] += fn;
  loads->tangential[hit.face] += on_plate - fn;
  loads->total += on_plate;
  loads->moment += hit.arm.cross(on_plate) - o.roll_torque_i;
  ++loads->contacts;
}

void DemWorld::ReduceForces(double kick_s) {
  const std::int64_t n = static_cast<std::int64_t>(p_.size());
  const int nt = settings_.threads;
  const double drag = settings_.viscous_drag;
  const Vec3 g = settings_.gravity;
  const DriftLimits limits = MakeDriftLimits();
  ForEachBlock(nt, n, [&](int blk, std::int64_t lo_i, std::int64_t hi_i) {
    std::int64_t bad = -1;
    bool far = false;
    for (std::int64_t i = lo_i; i < hi_i; ++i) {
      Vec3 fi = Vec3::Zero(), ti = Vec3::Zero();
      for (int tt = 0; tt < nt; ++tt) {
        if (i < block_lo_[tt] || i >= block_hi_[tt]) continue;
        const Accum& a = acc_[tt][i];
        fi += Vec3(a.f[0], a.f[1], a.f[2]);
        ti += Vec3(a.t[0], a.t[1], a.t[2]);
      }
      // The velocities the contacts saw (half-kicked within a step).
      const Motion& mo = motion_[i];
      const Vec3 v(mo.v[0], mo.v[1], mo.v[2]);
      fi += p_.mass[i] * g;
      if (drag > 0.0) fi -= drag * p_.mass[i] * v;
      if (!external_.empty()) fi += external_[i];
      force_[i] = fi;
      torque_[i] = ti;
      if (kick_s > 0.0) {
        // The step ends here for this grain: its drifted position, the second half kick ...
        const PosR& pr = pos_r_[i];
        p_.x[i] = Vec3(pr.x, pr.y, pr.z);
        p_.v[i] = v + kick_s * p_.inv_mass[i] * force_[i];
        p_.w[i] = Vec3(mo.w[0], mo.w[1], mo.w[2]) + kick_s * p_.inv_inertia[i] * torque_[i];
        // ... and, while its data is at hand, the next step's first half kick and drift (see ahead_).
        if (!KickDriftPack(i, limits, &far) && bad < 0) bad = i;
      }
    }
    drift_bad_[blk] = bad;
    drift_moved_[blk] = far;
  });
  ahead_ = kick_s > 0.0;
  plate_loads_ = plate_loads_thread_[0];
  for (int tt = 1; tt < nt; ++tt) {
    const PlateLoads& l = plate_loads_thread_[tt];
    for (int k = 0; k < kNumFaces; ++k) {
      plate_loads_.normal[k] += l.normal[k];
      plate_loads_.tangential[k] += l.tangential[k];
    }
    plate_loads_.total += l.total;
    plate_loads_.moment += l.moment;
    plate_loads_.contacts += l.contacts;
  }
}

DemWorld::DriftLimits DemWorld::MakeDriftLimits() const {
  const Container& b = container_;
  DriftLimits l;
  l.lo = b.lo;
  l.hi = b.hi;
  l.hi.z() = b.has_lid ? b.hi.z() : b.hi.z() + (b.hi.z() - b.lo.z());
  l.moved2 = 0.25 * settings_.skin_m * settings_.skin_m;
  return l;
}

bool DemWorld::KickDriftPack(std::int64_t i, const DriftLimits& l, bool* far) {
  const double dt = settings_.dt_s, half = 0.5 * dt;
  const Vec3 v = p_.v[i] + half * p_.inv_mass[i] * force_[i];
  const Vec3 w = p_.w[i] + half * p_.inv_inertia[i] * torque_[i];
  const Vec3 x = p_.x[i] + dt * v;
  Pack(i, x, v, w);
  const double r = p_.radius[i];
  *far = *far || (x - x_at_build_[i]).squaredNorm() > l.moved2;
  // NaN fails every comparison, so this also catches non-finite states.
  return x.x() > l.lo.x() - r && x.x() < l.hi.x() + r && x.y() > l.lo.y() - r && x.y() < l.hi.y() + r &&
         x.z() > l.lo.z() - r && x.z() < l.hi.z() + r && std::isfinite(v.squaredNorm() + w.squaredNorm());
}

void DemWorld::Step() {
  const std::int64_t n = static_cast<std::int64_t>(p_.size());
  const double dt = settings_.dt_s;
  const double half = 0.5 * dt;
  auto plate_accel = [this]() {
    const Plate& pl = *plate_;
    const double along = pl.drive_force_N + (plate_loads_.total + pl.mass_kg * settings_.gravity).dot(pl.axis);
    return along / pl.mass_kg;
  };
  const int nb = settings_.threads;
  // The first half kick and drift, unless the last step's reduction already made them.
  if (!ahead_) {
    const DriftLimits limits = MakeDriftLimits();
    ForEachBlock(nb, n, [&](int blk, std::int64_t lo, std::int64_t hi) {
      std::int64_t bad = -1;
      bool far = false;
      for (std::int64_t i = lo; i < hi; ++i) {
        if (!KickDriftPack(i, limits, &far) && bad < 0) bad = i;
      }
      drift_bad_[blk] = bad;
      drift_moved_[blk] = far;
    });
  }
  ahead_ = false;
  const bool rebuild = std::find(drift_moved_.begin(), drift_moved_.end(), 1) != drift_moved_.end();
  std::int64_t bad = -1;
  for (const std::int64_t b : drift_bad_) {
    if (b >= 0 && bad < 0) bad = b;
  }
  // The drift lives in the packed arrays until the reduction; the rebuild and the error message read the grains.
  if (rebuild || bad >= 0) {
    ForEachBlock(nb, n, [&](int, std::int64_t lo, std::int64_t hi) {
      for (std::int64_t i = lo; i < hi; ++i) {
        const PosR& pr = pos_r_[i];
        const Motion& m = motion_[i];
        p_.x[i] = Vec3(pr.x, pr.y, pr.z);
        p_.v[i] = Vec3(m.v[0], m.v[1], m.v[2]);
        p_.w[i] = Vec3(m.w[0], m.w[1], m.w[2]);
      }
    });
  }
  // A kinematic plate is where its owner put it for the end of this step.
  const bool driven = plate_ && !plate_->kinematic;
  if (driven) {
    Plate& pl = *plate_;
    pl.velocity += half * plate_accel() * pl.axis;
    pl.center += dt * pl.velocity;
  }
  ++step_;
  if (bad >= 0) ReportBadParticle(bad);
  if (plate_ && !(plate_->center.allFinite() && plate_->velocity.allFinite())) {
    throw SimulationError("DEM step " + std::to_string(step_) + ": the plate's state is not finite");
  }
  if (rebuild) BuildNeighbors();
  // The second half kick rides on the reduction's pass over the grains.
  ComputeForces(/*packed=*/true, /*kick_s=*/half);
  if (driven) plate_->velocity += half * plate_accel() * plate_->axis;
}

void DemWorld::Run(std::int64_t steps) {
  for (std::int64_t s = 0; s < steps; ++s) Step();
}

void DemWorld::ReportBadParticle(std::int64_t bad) const {
  const Container& b = container_;
  const Vec3& x = p_.x[bad];
  const std::string cause = !(x.allFinite() && p_.v[bad].allFinite() && p_.w[bad].allFinite())
                                ? "its state is not finite (NaN or inf)"
                                : "it left the container " + Vec(b.lo) + " to " + Vec(b.hi) + " m";
  throw SimulationError("DEM step " + std::to_string(step_) + " (t = " + FormatNumber(time_s()) + " s): particle " +
                        std::to_string(bad) + " at " + Vec(x) + " m with velocity " + Vec(p_.v[bad]) +
                        " m/s: " + cause + "; the time step may be too large");
}

double DemWorld::KineticEnergy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    e += 0.5 * p_.mass[i] * p_.v[i].squaredNorm() + 0.5 / p_.inv_inertia[i] * p_.w[i].squaredNorm();
  }
  return e;
}

double DemWorld::PotentialEnergy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < p_.size(); ++i) e -= p_.mass[i] * settings_.gravity.dot(p_.x[i]);
  return e;
}

double DemWorld::NormalElasticEnergy() const {
  // Hertz: F = (4/3) E* sqrt(R*) d^1.5, so U = (8/15) E* sqrt(R*) d^2.5.
  auto hertz = [](const ContactModel& m, double r_eff, double d) {
    return 0.4 * m.four_thirds_E_eff * std::sqrt(r_eff) * std::pow(d, 2.5);
  };
  double e = 0.0;
  const std::int32_t n = static_cast<std::int32_t>(p_.size());
  for (std::int32_t i = 0; i < n; ++i) {
    for (std::int32_t k = nl_start_[i]; k < nl_start_[i + 1]; ++k) {
      const std::int32_t j = nl_j_[k];
      const double rsum = p_.radius[i] + p_.radius[j];
      const double r = (p_.x[i] - p_.x[j]).norm();
      if (r < rsum) e += hertz(grain_grain_, p_.radius[i] * p_.radius[j] / rsum, rsum - r);
    }
    for (int w = 0; w < container_.NumWalls(); ++w) {
      const int axis = w < 2 ? 0 : (w < 4 ? 1 : 2);
      const double gap = (w % 2) == 0 ? p_.x[i][axis] - container_.lo[axis] : container_.hi[axis] - p_.x[i][axis];
      if (gap < p_.radius[i]) e += hertz(grain_wall_, p_.radius[i], p_.radius[i] - gap);
    }
  }
  return e;
}

double DemWorld::BytesPerParticle() const {
  const double n = static_cast<double>(p_.size());
  double bytes = 3.0 * sizeof(Vec3) * n + 4.0 * sizeof(double) * n;  // state
  bytes += (sizeof(std::int32_t) + sizeof(ContactHistory)) * static_cast<double>(nl_j_.capacity());
  bytes += static_cast<double>(nl_touch_.capacity() + plate_touch_.capacity());                  // touch flags
  bytes += sizeof(std::int32_t) * static_cast<double>(nl_start_.capacity()) + sizeof(Vec3) * n;  // list, x at build
  bytes += sizeof(ContactHistory) * static_cast<double>(wall_hist_.capacity() + plate_hist_.capacity());
  bytes += (sizeof(Accum) * settings_.threads + 2.0 * sizeof(Vec3) + sizeof(PosR) + sizeof(Motion)) * n;
  bytes += (4.0 * sizeof(std::int32_t) + sizeof(std::int64_t)) * n;  // rebuild scratch, wall slots
  for (const std::vector<std::int32_t>& list : near_)
    bytes += sizeof(std::int32_t) * static_cast<double>(list.capacity());
  return bytes / n;
}

}  // namespace granular_hopper::dem
