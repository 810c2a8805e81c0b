#include "granular_hopper/dem/probes.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "parallel_blocks.h"

namespace granular_hopper::dem {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kStillPlateMps = 1e-6;
constexpr double kFloorShareOfPeak = 0.25;
constexpr double kMinFloorMps = 1e-3;

// The divisor of eq. 2: the plate's speed squared, or the floor's when the plate is slower.
double VNormDivisor(const Vec3& vplate, double floor_mps) {
  return std::max(vplate.squaredNorm(), floor_mps * floor_mps);
}
}  // namespace

double VNormFloor(double peak_plate_speed_mps) {
  return std::max(kMinFloorMps, kFloorShareOfPeak * peak_plate_speed_mps);
}

NormalizedVelocity NormalizeVelocity(const Vec3& vp, const Vec3& vplate, double floor_mps) {
  const double s2 = VNormDivisor(vplate, floor_mps);
  if (!(s2 > kStillPlateMps * kStillPlateMps)) return {kNaN, kNaN, kNaN};
  return {vplate.dot(vp) / s2, vplate.x() * vp.x() / s2, vplate.z() * vp.z() / s2};
}

AddedMassRegion MeasureAddedMass(const Particles& p, const Plate& plate, double threshold, double reach_m,
                                 double floor_mps, int threads) {
  AddedMassRegion r;
  const Vec3& vpl = plate.velocity;
  const double s2 = VNormDivisor(vpl, floor_mps);
  if (!(s2 > kStillPlateMps * kStillPlateMps)) {
    r.mass_kg = r.thickness_m = r.offset_m = r.mean_v_norm = kNaN;
    return r;
  }
  const Vec3 lo = plate.center - plate.half_extents - Vec3::Constant(reach_m);
  const Vec3 hi = plate.center + plate.half_extents + Vec3::Constant(reach_m);
  const double bottom = plate.center.z() - plate.half_extents.z();
  // Each thread scans the block of grains the world's passes gave it (their lines are in its cache); the few
  // grains found are summed in index order, so the result does not depend on the thread count.
  const int blocks = std::max(1, threads);
  std::vector<std::vector<std::int32_t>> found(static_cast<std::size_t>(blocks));
  internal::ForEachBlock(blocks, static_cast<std::int64_t>(p.size()), [&](int b, std::int64_t i0, std::int64_t i1) {
    std::vector<std::int32_t>& mine = found[static_cast<std::size_t>(b)];
    for (std::int64_t i = i0; i < i1; ++i) {
      const Vec3& x = p.x[i];
      if ((x.array() < lo.array()).any() || (x.array() > hi.array()).any()) continue;
      if (vpl.dot(p.v[i]) / s2 > threshold) mine.push_back(static_cast<std::int32_t>(i));
    }
  });
  std::vector<double> depth_below;
  double mx = 0.0, sum_v = 0.0;
  for (const std::vector<std::int32_t>& block : found) {
    for (const std::int32_t i : block) {
      const Vec3& x = p.x[i];
      r.mass_kg += p.mass[i];
      ++r.grains;
      mx += p.mass[i] * x.x();
      sum_v += vpl.dot(p.v[i]) / s2;
      depth_below.push_back(std::max(0.0, bottom - (x.z() - p.radius[i])));
    }
  }
  if (r.grains == 0) return r;
  r.offset_m = mx / r.mass_kg - plate.center.x();
  r.mean_v_norm = sum_v / static_cast<double>(r.grains);
  // 95th percentile: a few stray fast grains must not set the thickness.
  const std::size_t k = std::min(depth_below.size() - 1, static_cast<std::size_t>(0.95 * depth_below.size()));
  std::nth_element(depth_below.begin(), depth_below.begin() + static_cast<std::ptrdiff_t>(k), depth_below.end());
  r.thickness_m = depth_below[k];
  return r;
}

double HighestGrainUnder(const Particles& p, double cx, double cy, double half_x, double half_y) {
  double top = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double dx = std::max(0.0, std::abs(p.x[i].x() - cx) - half_x);
    const double dy = std::max(0.0, std::abs(p.x[i].y() - cy) - half_y);
    const double r = p.radius[i], d2 = dx * dx + dy * dy;
    if (d2 < r * r) top = std::max(top, p.x[i].z() + std::sqrt(r * r - d2));
  }
  return top;
}

core::ParticleView ViewOf(const Particles& p, const Vec3& origin, double added_mass_threshold,
                          double v_norm_floor_mps) {
  core::ParticleView v;
  v.x = &p.x;
  v.v = &p.v;
  v.radius = &p.radius;
  v.origin = origin;
  v.added_mass_threshold = added_mass_threshold;
  v.v_norm_floor_mps = v_norm_floor_mps;
  return v;
}

}  // namespace granular_hopper::dem
