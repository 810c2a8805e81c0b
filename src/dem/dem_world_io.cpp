// A DemWorld written and read back whole, for checkpoints of long runs: every member that the next step reads.
#include <cstring>
#include <istream>
#include <ostream>
#include <stdexcept>

#include "granular_hopper/core/binary_io.h"
#include "granular_hopper/dem/dem_world.h"

namespace granular_hopper::dem {

namespace {

constexpr char kMagic[8] = {'G', 'H', 'W', 'O', 'R', 'L', 'D', '2'};

using core::GetOptionalRecord;
using core::GetRawRecord;
using core::GetRecord;
using core::GetVectorRecord;
using core::PutOptionalRecord;
using core::PutRecord;
using core::PutVectorRecord;

}  // namespace

void WriteParticles(std::ostream& out, const Particles& p) {
  PutVectorRecord(out, p.x);
  PutVectorRecord(out, p.v);
  PutVectorRecord(out, p.w);
  PutVectorRecord(out, p.radius);
  PutVectorRecord(out, p.mass);
  PutVectorRecord(out, p.inv_mass);
  PutVectorRecord(out, p.inv_inertia);
}

void ReadParticles(std::istream& in, Particles* p) {
  GetVectorRecord(in, &p->x, "positions");
  GetVectorRecord(in, &p->v, "velocities");
  GetVectorRecord(in, &p->w, "spins");
  GetVectorRecord(in, &p->radius, "radii");
  GetVectorRecord(in, &p->mass, "masses");
  GetVectorRecord(in, &p->inv_mass, "inverse masses");
  GetVectorRecord(in, &p->inv_inertia, "inverse inertias");
  const std::size_t n = p->x.size();
  if (p->v.size() != n || p->w.size() != n || p->radius.size() != n || p->mass.size() != n || p->inv_mass.size() != n ||
      p->inv_inertia.size() != n)
    throw std::runtime_error("checkpoint: the grains' arrays differ in length");
}

DemWorld::DemWorld(ContactModel grain_grain, ContactModel grain_wall)
    : grain_grain_(std::move(grain_grain)), grain_wall_(std::move(grain_wall)) {}

void DemWorld::Save(std::ostream& out) const {
  out.write(kMagic, sizeof(kMagic));
  PutRecord(out, grain_grain_);
  PutRecord(out, grain_wall_);
  PutOptionalRecord(out, grain_plate_);
  PutRecord(out, container_);
  PutRecord(out, settings_);
  PutOptionalRecord(out, plate_);
  PutRecord(out, plate_loads_);
  PutRecord(out, step_);
  PutRecord(out, rebuilds_);
  PutRecord(out, max_radius_);
  PutRecord(out, first_build_);
  WriteParticles(out, p_);
  PutVectorRecord(out, nl_start_);
  PutVectorRecord(out, nl_j_);
  PutVectorRecord(out, nl_hist_);
  PutVectorRecord(out, nl_touch_);
  PutVectorRecord(out, x_at_build_);
  PutVectorRecord(out, wall_slot_);
  PutVectorRecord(out, wall_hist_);
  PutVectorRecord(out, plate_hist_);
  PutVectorRecord(out, plate_touch_);
  PutVectorRecord(out, block_lo_);
  PutVectorRecord(out, block_hi_);
  PutVectorRecord(out, force_);
  PutVectorRecord(out, torque_);
  PutVectorRecord(out, external_);
  if (!out) throw std::runtime_error("checkpoint: DEM world write failed");
}

DemWorld DemWorld::Load(std::istream& in) {
  char magic[sizeof(kMagic)];
  in.read(magic, sizeof(magic));
  if (!in || std::memcmp(magic, kMagic, sizeof(kMagic)) != 0)
    throw std::runtime_error("not a granular_hopper DEM checkpoint");
  ContactModel gg = GetRawRecord<ContactModel>(in, "grain-grain law");
  ContactModel gw = GetRawRecord<ContactModel>(in, "grain-wall law");
  DemWorld w(std::move(gg), std::move(gw));
  w.grain_plate_ = GetOptionalRecord<ContactModel>(in, "grain-plate law");
  w.container_ = GetRawRecord<Container>(in, "container");
  GetRecord(in, &w.settings_, "settings");
  w.plate_ = GetOptionalRecord<Plate>(in, "plate");
  w.plate_loads_ = GetRawRecord<PlateLoads>(in, "plate loads");
  GetRecord(in, &w.step_, "step");
  GetRecord(in, &w.rebuilds_, "rebuilds");
  GetRecord(in, &w.max_radius_, "largest radius");
  GetRecord(in, &w.first_build_, "first build");
  ReadParticles(in, &w.p_);
  GetVectorRecord(in, &w.nl_start_, "neighbour list");
  GetVectorRecord(in, &w.nl_j_, "neighbour list");
  GetVectorRecord(in, &w.nl_hist_, "contact histories");
  GetVectorRecord(in, &w.nl_touch_, "contact flags");
  GetVectorRecord(in, &w.x_at_build_, "positions at the last rebuild");
  GetVectorRecord(in, &w.wall_slot_, "wall slots");
  GetVectorRecord(in, &w.wall_hist_, "wall histories");
  GetVectorRecord(in, &w.plate_hist_, "plate histories");
  GetVectorRecord(in, &w.plate_touch_, "plate flags");
  GetVectorRecord(in, &w.block_lo_, "thread blocks");
  GetVectorRecord(in, &w.block_hi_, "thread blocks");
  GetVectorRecord(in, &w.force_, "forces");
  GetVectorRecord(in, &w.torque_, "torques");
  GetVectorRecord(in, &w.external_, "external forces");
  const std::size_t n = w.p_.size();
  if (n == 0 || w.force_.size() != n || w.torque_.size() != n || w.x_at_build_.size() != n ||
      w.nl_start_.size() != n + 1 || w.settings_.threads < 1 ||
      w.block_lo_.size() != static_cast<std::size_t>(w.settings_.threads) + 1)
    throw std::runtime_error("checkpoint: inconsistent DEM state");
  w.AllocateScratch();
  return w;
}

}  // namespace granular_hopper::dem
