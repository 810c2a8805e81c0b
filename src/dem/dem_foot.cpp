#include "granular_hopper/dem/dem_foot.h"

#include <cmath>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::dem {

using core::FormatNumber;

DemFoot::DemFoot(DemPlateConfig config, const DemProgress& progress) : config_(std::move(config)) {
  config_.Validate();
  std::shared_ptr<DemWorld> world = MakeBedWorld(config_, PrepareSortedBed(config_, progress, nullptr, nullptr));
  Plate foot;
  foot.half_extents = 0.5 * config_.plate_size_m;
  foot.mass_kg = config_.plate_mass_kg;
  foot.kinematic = true;
  foot.center = Vec3(0.5 * config_.bed.box_size_m.x(), 0.5 * config_.bed.box_size_m.y(),
                     config_.bed.box_size_m.z() + 1.0);  // 1 m above the box: out of reach until Reset places it
  world->SetPlate(foot, GrainPlateModel(config_));
  fresh_ = std::move(world);
  world_ = std::make_unique<DemWorld>(*fresh_);
}

DemFoot::DemFoot(const DemFoot& o)
    : config_(o.config_),
      fresh_(o.fresh_),
      world_(std::make_unique<DemWorld>(*o.world_)),
      origin_(o.origin_),
      load_(o.load_),
      peak_speed_mps_(o.peak_speed_mps_),
      steps_(o.steps_) {}

std::unique_ptr<robot::FootBed> DemFoot::Clone() const { return std::unique_ptr<robot::FootBed>(new DemFoot(*this)); }

void DemFoot::Reset(const robot::FootMotion& pose) {
  world_ = std::make_unique<DemWorld>(*fresh_);
  // The sole's centre goes `start_back` behind the box centre, centred in y, on the highest grain under it.
  const Vec3 box = config_.bed.box_size_m;
  const double cx = 0.5 * box.x() - config_.plate_start_back_m, cy = 0.5 * box.y();
  const Vec3 half = 0.5 * config_.plate_size_m;
  const double top = HighestGrainUnder(world_->particles(), cx, cy, half.x(), half.y());
  origin_ = Vec3(cx - pose.p_WSo.x(), cy, top);
  steps_ = 0;
  peak_speed_mps_ = 0.0;
  Place(pose);
  // The sole only touches the highest grain: no load until the first step evaluates the grains with the foot here
  // (evaluating twice at one state would advance the contacts' tangential histories twice).
  load_ = robot::FootLoad{};
}

void DemFoot::Place(const robot::FootMotion& m) {
  if (!(m.p_WSo.allFinite() && m.v_WSo.allFinite() && std::isfinite(m.angle_rad) && std::isfinite(m.w_radps))) {
    throw core::SimulationError("DEM foot: the robot's foot pose or velocity is not finite at DEM step " +
                                std::to_string(steps_));
  }
  Plate& foot = world_->mutable_plate();
  foot.pitch_rad = m.angle_rad;
  foot.pitch_rate_radps = m.w_radps;
  // The box's centre sits half its thickness above the sole's centre, along the foot's z.
  const Vec3 a = foot.ToWorld(Vec3(0.0, 0.0, foot.half_extents.z()));
  const Vec3 p_So(m.p_WSo.x(), 0.0, m.p_WSo.y());
  foot.center = p_So + origin_ + a;
  foot.velocity = Vec3(m.v_WSo.x(), 0.0, m.v_WSo.y()) + m.w_radps * Vec3(-a.z(), 0.0, a.x());
  peak_speed_mps_ = std::max(peak_speed_mps_, m.v_WSo.norm());
}

void DemFoot::ReadLoad() {
  const PlateLoads& l = world_->plate_loads();
  const Plate& foot = world_->plate();
  const Vec3 a = foot.ToWorld(Vec3(0.0, 0.0, foot.half_extents.z()));  // sole centre to box centre
  load_.F_So_W = robot::Vec2(l.total.x(), l.total.z());
  // Nose-up (x toward z) is a moment about -y; carried from the box centre to the sole centre.
  load_.M_So_Nm = -l.moment.y() + (a.x() * l.total.z() - a.z() * l.total.x());
  load_.contacts = l.contacts;
}

void DemFoot::Advance(const robot::FootMotion& at_end) {
  Place(at_end);
  world_->Step();
  ++steps_;
  ReadLoad();
}

core::ParticleView DemFoot::Grains() const {
  return ViewOf(world_->particles(), origin_, config_.added_mass_threshold, VNormFloor(peak_speed_mps_));
}

double DemFoot::AddedMass() const {
  return MeasureAddedMass(world_->particles(), world_->plate(), config_.added_mass_threshold,
                          config_.added_mass_reach_m, VNormFloor(peak_speed_mps_), world_->settings().threads)
      .mass_kg;
}

std::string DemFoot::Describe() const {
  const GrainSpec& g = config_.bed.grain;
  return "DEM bed: " + std::to_string(world_->particles().size()) + " grains r=" + FormatNumber(g.radius_m) +
         " m, E=" + FormatNumber(g.youngs_modulus_Pa) + " Pa, mu=" + FormatNumber(g.friction) + " grain-grain, " +
         FormatNumber(config_.plate_friction) + " grain-foot, mu_r=" + FormatNumber(g.rolling_friction) + ", dt " +
         core::FormatShort(TimeStep()) + " s, " + std::to_string(config_.threads) + " thread(s)";
}

}  // namespace granular_hopper::dem
