// What the paper reads off the particle field (§III): the normalised particle velocity (eq. 2) with its
// horizontal and vertical parts (Fig. 8, 9), and the added-mass region that moves with the plate.
#pragma once

#include <vector>

#include "granular_hopper/core/plate_backend.h"
#include "granular_hopper/dem/dem_world.h"

namespace granular_hopper::dem {

/// Eq. 2 per grain, split so that v_norm = horizontal + vertical (+ a y part, zero for a plate pushed in x-z):
/// horizontal = v_plate,x v_p,x / |v_plate|^2, vertical = v_plate,z v_p,z / |v_plate|^2.
struct NormalizedVelocity {
  double v_norm = 0.0;
  double horizontal = 0.0;
  double vertical = 0.0;
};

/// Eq. 2 divides by the plate's speed squared, so as the plate stops every slow grain becomes "fast" (v_norm grows
/// without bound, the added mass with it). Below a floor speed the divisor is the floor's square instead: eq. 2 as
/// is while the plate moves faster than the floor, and the grains' velocity along the plate's over the floor when it
/// is slower, which goes to 0 with the plate. The floor: 25 % of the trial's peak plate speed so far, and at least
/// 1 mm/s (before the plate has moved, every grain reads about 0).
double VNormFloor(double peak_plate_speed_mps);
/// With floor_mps = 0 the ratio is undefined (NaN in every part) while the plate is (almost) still.
NormalizedVelocity NormalizeVelocity(const Vec3& v_particle, const Vec3& v_plate, double floor_mps);

struct AddedMassRegion {
  double mass_kg = 0.0;  // grains with v_norm above the threshold
  std::size_t grains = 0;
  double thickness_m = 0.0;  // how far the region reaches below the plate's bottom face (95th percentile)
  double offset_m = 0.0;     // centroid ahead of the plate centre, along the horizontal push (+x)
  double mean_v_norm = 0.0;
};

/// The region of grains moving with the plate (v_norm > threshold), within `reach` of the plate (so that
/// far-away grains that happen to move the same way are not counted), v_norm taken with the floor speed (see
/// VNormFloor). With floor_mps = 0, NaN fields while the plate is still. `threads` scan the grains in the world's
/// blocks (pass the world's thread count when measuring every step); the result is the same for any count.
AddedMassRegion MeasureAddedMass(const Particles& p, const Plate& plate, double threshold, double reach_m,
                                 double floor_mps, int threads = 1);

/// Highest point of any grain under a footprint centred at (cx, cy) with half sizes half_x, half_y, counting grains
/// centred just outside it whose sphere reaches under an edge (a body lowered there first touches that point).
/// 0 if no grain is under it.
double HighestGrainUnder(const Particles& p, double cx, double cy, double half_x, double half_y);

/// The grains as a backend shows them: positions less `origin`, v_norm against a body with this floor speed.
core::ParticleView ViewOf(const Particles& p, const Vec3& origin, double added_mass_threshold, double v_norm_floor_mps);

}  // namespace granular_hopper::dem
