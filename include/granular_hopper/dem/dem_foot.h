// The robot's foot on the DEM bed: a kinematic box in the grains, moved every DEM step by the robot's dynamics
// (robot::FootBed), reporting the grains' wrench on it. The bed, its laws and the time step are the plate
// study's (DemPlateConfig); the plate fields describe the foot: its collision box, its mass (for the contacts'
// effective mass), the grain-foot friction, where it stands, and rest_time_max is the longest settle.
#pragma once

#include <memory>
#include <string>

#include "granular_hopper/dem/dem_plate.h"
#include "granular_hopper/robot/foot_bed.h"

namespace granular_hopper::dem {

class DemFoot final : public robot::FootBed {
 public:
  /// Prepares the bed (or reads it from the cache). Throws InvalidArgument for a bad config.
  explicit DemFoot(DemPlateConfig config, const DemProgress& progress = nullptr);

  void Reset(const robot::FootMotion& pose) override;
  void Advance(const robot::FootMotion& at_end) override;
  const robot::FootLoad& Load() const override { return load_; }
  double TimeStep() const override { return config_.TimeStep(); }
  double SettleTimeMax() const override { return config_.rest_time_max_s; }
  std::unique_ptr<robot::FootBed> Clone() const override;
  std::string Describe() const override;
  core::ParticleView Grains() const override;
  double AddedMass() const override;

 private:
  DemFoot(const DemFoot& other);
  void Place(const robot::FootMotion& m);
  void ReadLoad();

  DemPlateConfig config_;
  std::shared_ptr<const DemWorld> fresh_;  // the prepared bed with the foot's box far above it, shared by clones
  std::unique_ptr<DemWorld> world_;
  Vec3 origin_ = Vec3::Zero();  // W in the box's frame: a point p_W of the robot's world is at p_W + origin_
  robot::FootLoad load_;
  double peak_speed_mps_ = 0.0;  // of the foot since Reset, for eq. 2's floor speed
  std::int64_t steps_ = 0;
};

}  // namespace granular_hopper::dem
