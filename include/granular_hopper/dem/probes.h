// What the paper reads off the particle field (§III): the normalised particle velocity (eq. 2) with its
// horizontal and vertical parts (Fig. 8, 9), and the added-mass region that moves with the plate.
#pragma once

#include <vector>

#include "granular_hopper/dem/dem_world.h"

namespace granular_hopper::dem {

/// Eq. 2 per grain, split so that v_norm = horizontal + vertical (+ a y part, zero for a plate pushed in x-z):
/// horizontal = v_plate,x v_p,x / |v_plate|^2, vertical = v_plate,z v_p,z / |v_plate|^2.
struct NormalizedVelocity {
  double v_norm = 0.0;
  double horizontal = 0.0;
  double vertical = 0.0;
};

/// NaN in every part while the plate is (almost) still: the ratio is undefined.
NormalizedVelocity NormalizeVelocity(const Vec3& v_particle, const Vec3& v_plate);

struct AddedMassRegion {
  double mass_kg = 0.0;  // grains with v_norm above the threshold
  std::size_t grains = 0;
  double thickness_m = 0.0;  // how far the region reaches below the plate's bottom face (95th percentile)
  double offset_m = 0.0;     // centroid ahead of the plate centre, along the horizontal push (+x)
  double mean_v_norm = 0.0;
};

/// The region of grains moving with the plate (v_norm > threshold), within `reach` of the plate (so that
/// far-away grains that happen to move the same way are not counted). NaN fields while the plate is still.
AddedMassRegion MeasureAddedMass(const Particles& p, const Plate& plate, double threshold, double reach_m);

}  // namespace granular_hopper::dem
