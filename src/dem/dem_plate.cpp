#include "granular_hopper/dem/dem_plate.h"

#include <cmath>
#include <cstring>
#include <istream>
#include <ostream>

#include "granular_hopper/core/binary_io.h"
#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/stop.h"

namespace granular_hopper::dem {

using core::FormatNumber;
using core::Interval;
using core::RequireIn;

void DemPlateConfig::Validate() const {
  bed.Validate();
  RequireIn("plate mass", plate_mass_kg, Interval::Positive(), "kg");
  for (int a = 0; a < 3; ++a) RequireIn("plate size", plate_size_m[a], Interval::Positive(), "m");
  core::CheckAs("grain plate_friction", [&] { MindlinTangential(plate_friction, 1.0); });
  // Before where it starts: a plate wider than the box has no room to start anywhere.
  if (plate_size_m.x() >= bed.box_size_m.x() || plate_size_m.y() >= bed.box_size_m.y()) {
    throw core::InvalidArgument("plate " + FormatNumber(plate_size_m.x()) + " x " + FormatNumber(plate_size_m.y()) +
                                " m does not fit in the bed box " + FormatNumber(bed.box_size_m.x()) + " x " +
                                FormatNumber(bed.box_size_m.y()) + " m");
  }
  const double room = 0.5 * (bed.box_size_m.x() - plate_size_m.x());
  RequireIn("plate_start_back", plate_start_back_m, Interval::Closed(-room, room), "m");
  RequireIn("time_step_fraction", time_step_fraction, Interval::OpenClosed(0.0, 0.5));
  RequireIn("threads", threads, Interval::Closed(1, 1024));
  RequireIn("rest_time_max", rest_time_max_s, Interval::Closed(0.0, 10.0), "s");
  RequireIn("added_mass threshold", added_mass_threshold, Interval::Closed(0.0, 2.0));
  RequireIn("added_mass reach", added_mass_reach_m, Interval::Closed(0.0, 10.0), "m");
  if (dt_override_s != 0.0 && !(dt_override_s > 0.0 && dt_override_s <= MaxTimeStep())) {
    throw core::InvalidArgument("time step dt = " + FormatNumber(dt_override_s) + " s is out of range: expected (0, " +
                                FormatNumber(MaxTimeStep()) + "] s, half the Rayleigh critical step " +
                                FormatNumber(2.0 * MaxTimeStep()) + " s of the smallest grain");
  }
}

double DemPlateConfig::MaxTimeStep() const {
  const GrainSpec& g = bed.grain;
  return 0.5 * RayleighTimeStep(g.radius_m * (1.0 - g.radius_spread), g.density_kg_m3,
                                HertzNormal(g.youngs_modulus_Pa, g.poisson_ratio));
}

double DemPlateConfig::TimeStep() const {
  return dt_override_s > 0.0 ? dt_override_s : 2.0 * time_step_fraction * MaxTimeStep();
}

namespace {

// Cells of one neighbour-list cell (two diameters): neighbours end up within a few cache lines.
void SortForThePairLoop(Particles& bed) {
  double max_r = 0.0;
  for (double r : bed.radius) max_r = std::max(max_r, r);
  SortSpatially(bed, 2.0 * max_r);
}

}  // namespace

Particles PrepareSortedBed(const DemPlateConfig& config, const DemProgress& progress, BedStats* stats,
                           bool* from_cache) {
  Particles bed =
      PrepareBedCached(config.bed, config.cache_dir, progress, stats, from_cache, config.checkpoint, config.bed_engine);
  SortForThePairLoop(bed);
  return bed;
}

std::unique_ptr<DemWorld> MakeBedWorld(const DemPlateConfig& config, Particles bed) {
  const GrainSpec& g = config.bed.grain;
  DemSettings s;
  s.dt_s = config.TimeStep();
  s.threads = config.threads;
  s.gravity = Vec3(0.0, 0.0, -config.bed.gravity_mps2);  // the gravity the bed was prepared under
  s.overlap_tolerance = 0.2;                             // a settled bed carries its contact overlaps
  return std::make_unique<DemWorld>(std::move(bed), BedContainer(config.bed),
                                    GrainGrainModel(g, g.youngs_modulus_Pa, g.rolling_friction),
                                    GrainWallModel(g, g.youngs_modulus_Pa, g.rolling_friction), s);
}

ContactModel GrainPlateModel(const DemPlateConfig& config) {
  const GrainSpec& g = config.bed.grain;
  return ContactModel(HertzNormal(g.youngs_modulus_Pa, g.poisson_ratio), RestitutionDamping(g.restitution),
                      MindlinTangential(config.plate_friction, 1.0),
                      SdsRolling(g.rolling_stiffness_N_per_m, g.rolling_damping_Ns_per_m, g.rolling_friction));
}

DemPlate::DemPlate(DemPlateConfig config, const DemProgress& progress) : config_(std::move(config)) {
  config_.Validate();
  bed_ = PrepareSortedBed(config_, progress, &bed_stats_, &bed_from_cache_);
  Reset(1.57079632679489661923);
}

DemPlate::DemPlate(DemPlateConfig config, Particles bed) : config_(std::move(config)) {
  config_.Validate();
  SortForThePairLoop(bed);
  bed_stats_ = MeasureBed(bed, BedContainer(config_.bed));
  bed_ = std::move(bed);
  Reset(1.57079632679489661923);
}

void DemPlate::Reset(double angle_rad) {
  RequireIn("drive angle", angle_rad, Interval::OpenClosed(0.0, 1.57079632679489661923), "rad");
  // The rest does not depend on the drive angle (the plate sinks straight down), and it takes thousands of steps:
  // every Reset after the first starts from a copy of the rested world.
  if (rested_) {
    world_ = std::make_unique<DemWorld>(*rested_);
  } else {
    RestPlate();
  }
  Plate& pl = world_->mutable_plate();
  axis_ = Vec3(std::cos(angle_rad), 0.0, -std::sin(angle_rad));
  pl.axis = axis_;
  origin_ = pl.BottomCenter();
  step_ = 0;
  peak_speed_mps_ = 0.0;
  state_ = core::PlateState{};
  UpdateState();
}

void DemPlate::RestPlate() {
  world_ = MakeBedWorld(config_, bed_);
  // The plate starts just above the highest grain inside its footprint, centred in y, `start_back` behind centre.
  Plate plate;
  plate.half_extents = 0.5 * config_.plate_size_m;
  plate.mass_kg = config_.plate_mass_kg;
  const Vec3 box = config_.bed.box_size_m;
  const double cx = 0.5 * box.x() - config_.plate_start_back_m, cy = 0.5 * box.y();
  // The highest grain under the footprint (otherwise the plate starts inside one and throws it out at metres per
  // second).
  const double top = HighestGrainUnder(world_->particles(), cx, cy, plate.half_extents.x(), plate.half_extents.y());
  plate.center = Vec3(cx, cy, top + plate.half_extents.z() + 1e-6);  // 1 um clear of the highest grain
  plate.axis = Vec3(0.0, 0.0, -1.0);
  world_->SetPlate(plate, GrainPlateModel(config_));
  // Rest: let it sink under its own weight until the bed carries it, then start from rest (as the LAMMPS anchor).
  const double weight = plate.mass_kg * config_.bed.gravity_mps2;
  const std::int64_t max_rest = std::llround(config_.rest_time_max_s / config_.TimeStep());
  for (std::int64_t k = 0; k < max_rest && world_->plate_loads().total.z() < weight; ++k) {
    // On the paper's bed the rest alone is ~10^10 particle-steps: a stop request must not wait for it.
    if (k % 256 == 0 && core::StopRequested()) throw core::Interrupted("the plate's rest on the bed interrupted");
    world_->Step();
  }
  world_->mutable_plate().velocity.setZero();
  rested_ = std::make_unique<DemWorld>(*world_);
}

void DemPlate::Step(double drive_force_N) {
  if (!std::isfinite(drive_force_N)) {
    throw core::SimulationError("DEM plate: drive force " + FormatNumber(drive_force_N) + " N at step " +
                                std::to_string(step_) + " is not finite");
  }
  world_->mutable_plate().drive_force_N = drive_force_N;
  world_->Step();
  ++step_;
  state_.drive_force_N = drive_force_N;
  UpdateState();
}

void DemPlate::UpdateState() {
  const Plate& pl = world_->plate();
  const PlateLoads& loads = world_->plate_loads();
  core::PlateState& st = state_;
  st.t_s = static_cast<double>(step_) * TimeStep();
  st.p_WPo_m = pl.BottomCenter() - origin_;
  st.v_WPo_mps = pl.velocity;
  st.s_axis_m = st.p_WPo_m.dot(axis_);
  st.v_axis_mps = pl.velocity.dot(axis_);
  // DEM faces and core faces share their order: bottom, top, front, back, left, right.
  for (int f = 0; f < kNumFaces; ++f) {
    st.faces[f].normal_W = loads.normal[f];
    st.faces[f].tangential_W = loads.tangential[f];
  }
  st.F_Po_W_N = loads.total;
  st.n_bottom_N = std::max(0.0, loads.normal[0].z());
  st.f_friction_N = loads.tangential[0].norm();
  peak_speed_mps_ = std::max(peak_speed_mps_, pl.velocity.norm());
  added_mass_ = MeasureAddedMass(world_->particles(), pl, config_.added_mass_threshold, config_.added_mass_reach_m,
                                 VNormFloor(peak_speed_mps_), world_->settings().threads);
  st.added_mass_kg = added_mass_.mass_kg;
}

void DemPlate::SetPlateStartBack(double back_m) {
  DemPlateConfig c = config_;
  c.plate_start_back_m = back_m;
  c.Validate();
  if (c.plate_start_back_m != config_.plate_start_back_m) rested_.reset();  // the plate rests elsewhere
  config_ = c;
}

namespace {
constexpr char kPlateMagic[8] = {'G', 'H', 'P', 'L', 'A', 'T', 'E', '1'};
}  // namespace

void DemPlate::Save(std::ostream& out) const {
  out.write(kPlateMagic, sizeof(kPlateMagic));
  WriteParticles(out, bed_);
  core::PutRecord(out, bed_stats_);
  core::PutRecord(out, bed_from_cache_);
  core::PutRecord(out, config_.plate_start_back_m);
  core::PutRecord(out, origin_);
  core::PutRecord(out, axis_);
  core::PutRecord(out, state_);
  core::PutRecord(out, added_mass_);
  core::PutRecord(out, peak_speed_mps_);
  core::PutRecord(out, step_);
  world_->Save(out);
  // The rested world is not kept: a later Reset rests the plate again from the bed, which gives the same world.
}

std::unique_ptr<DemPlate> DemPlate::Load(DemPlateConfig config, std::istream& in) {
  char magic[sizeof(kPlateMagic)];
  in.read(magic, sizeof(magic));
  if (!in || std::memcmp(magic, kPlateMagic, sizeof(magic)) != 0)
    throw std::runtime_error("not a granular_hopper DEM plate checkpoint");
  config.Validate();
  std::unique_ptr<DemPlate> p(new DemPlate(std::move(config), Restoring{}));
  ReadParticles(in, &p->bed_);
  core::GetRecord(in, &p->bed_stats_, "bed stats");
  core::GetRecord(in, &p->bed_from_cache_, "bed source");
  double back = 0.0;
  core::GetRecord(in, &back, "plate start");
  p->SetPlateStartBack(back);
  core::GetRecord(in, &p->origin_, "plate origin");
  core::GetRecord(in, &p->axis_, "drive axis");
  core::GetRecord(in, &p->state_, "plate state");
  core::GetRecord(in, &p->added_mass_, "added mass");
  core::GetRecord(in, &p->peak_speed_mps_, "peak speed");
  core::GetRecord(in, &p->step_, "plate step");
  p->world_ = std::make_unique<DemWorld>(DemWorld::Load(in));
  if (p->world_->particles().size() != p->bed_.size()) {
    throw std::runtime_error("checkpoint: the plate's world has " + std::to_string(p->world_->particles().size()) +
                             " grains, its bed " + std::to_string(p->bed_.size()));
  }
  return p;
}

core::ParticleView DemPlate::Grains() const {
  return ViewOf(world_->particles(), origin_, config_.added_mass_threshold, VNormFloor(peak_speed_mps_));
}

std::string DemPlate::Describe() const {
  const GrainSpec& g = config_.bed.grain;
  return "DEM terrain: " + std::to_string(world_->particles().size()) + " grains r=" + FormatNumber(g.radius_m) +
         " m, E=" + FormatNumber(g.youngs_modulus_Pa) + " Pa, mu=" + FormatNumber(g.friction) + "/" +
         FormatNumber(config_.plate_friction) + ", mu_r=" + FormatNumber(g.rolling_friction) + ", porosity " +
         core::FormatShort(bed_stats_.porosity) + (bed_from_cache_ ? " (cached bed)" : "") + ", dt " +
         core::FormatShort(TimeStep()) + " s, " + std::to_string(config_.threads) + " thread(s)";
}

}  // namespace granular_hopper::dem
