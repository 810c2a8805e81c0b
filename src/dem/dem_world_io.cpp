// A DemWorld written and read back whole, for checkpoints of long runs: every member that the next step reads.
#include <cstring>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <type_traits>

#include "granular_hopper/dem/dem_world.h"

namespace granular_hopper::dem {

namespace {

constexpr char kMagic[8] = {'G', 'H', 'W', 'O', 'R', 'L', 'D', '1'};

// Records are raw bytes with their size in front: the laws, settings and plate are plain doubles, integers, bools
// and fixed-size Eigen vectors (no pointers), and a size that differs names a stream of another build.
template <typename T>
void Put(std::ostream& out, const T& v) {
  const std::uint32_t size = sizeof(T);
  out.write(reinterpret_cast<const char*>(&size), sizeof(size));
  out.write(reinterpret_cast<const char*>(&v), sizeof(T));
}

// One record of `size` bytes into dst, after checking the size written before it.
void GetBytes(std::istream& in, void* dst, std::uint32_t size, const char* what) {
  std::uint32_t written = 0;
  in.read(reinterpret_cast<char*>(&written), sizeof(written));
  if (!in || written != size)
    throw std::runtime_error(std::string("DEM checkpoint: ") + what + " unreadable (truncated, or another build's)");
  in.read(reinterpret_cast<char*>(dst), size);
  if (!in) throw std::runtime_error(std::string("DEM checkpoint: ") + what + " truncated");
}

template <typename T>
void Get(std::istream& in, T* v, const char* what) {
  GetBytes(in, v, sizeof(T), what);
}

template <typename T>
void PutVector(std::ostream& out, const std::vector<T>& v) {
  const std::uint64_t n = v.size();
  const std::uint32_t size = sizeof(T);
  out.write(reinterpret_cast<const char*>(&n), sizeof(n));
  out.write(reinterpret_cast<const char*>(&size), sizeof(size));
  if (n) out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
}

template <typename T>
void GetVector(std::istream& in, std::vector<T>* v, const char* what) {
  std::uint64_t n = 0;
  std::uint32_t size = 0;
  in.read(reinterpret_cast<char*>(&n), sizeof(n));
  in.read(reinterpret_cast<char*>(&size), sizeof(size));
  if (!in || size != sizeof(T) || n > (1ULL << 36))
    throw std::runtime_error(std::string("DEM checkpoint: ") + what + " unreadable (truncated, or another build's)");
  v->resize(n);
  if (n) in.read(reinterpret_cast<char*>(v->data()), static_cast<std::streamsize>(n * sizeof(T)));
  if (!in) throw std::runtime_error(std::string("DEM checkpoint: ") + what + " truncated");
}

template <typename T>
void PutOptional(std::ostream& out, const std::optional<T>& v) {
  Put(out, static_cast<std::uint8_t>(v.has_value()));
  if (v) Put(out, *v);
}

// T without a default constructor (a contact model) is read into raw storage and copied out.
template <typename T>
T GetRaw(std::istream& in, const char* what) {
  alignas(T) unsigned char buf[sizeof(T)];
  GetBytes(in, buf, sizeof(T), what);
  return *reinterpret_cast<const T*>(buf);
}

template <typename T>
std::optional<T> GetOptional(std::istream& in, const char* what) {
  std::uint8_t has = 0;
  Get(in, &has, what);
  if (!has) return std::nullopt;
  return GetRaw<T>(in, what);
}

void PutParticles(std::ostream& out, const Particles& p) {
  PutVector(out, p.x);
  PutVector(out, p.v);
  PutVector(out, p.w);
  PutVector(out, p.radius);
  PutVector(out, p.mass);
  PutVector(out, p.inv_mass);
  PutVector(out, p.inv_inertia);
}

void GetParticles(std::istream& in, Particles* p) {
  GetVector(in, &p->x, "positions");
  GetVector(in, &p->v, "velocities");
  GetVector(in, &p->w, "spins");
  GetVector(in, &p->radius, "radii");
  GetVector(in, &p->mass, "masses");
  GetVector(in, &p->inv_mass, "inverse masses");
  GetVector(in, &p->inv_inertia, "inverse inertias");
  const std::size_t n = p->x.size();
  if (p->v.size() != n || p->w.size() != n || p->radius.size() != n || p->mass.size() != n || p->inv_mass.size() != n ||
      p->inv_inertia.size() != n)
    throw std::runtime_error("DEM checkpoint: the grains' arrays differ in length");
}

}  // namespace

DemWorld::DemWorld(ContactModel grain_grain, ContactModel grain_wall)
    : grain_grain_(std::move(grain_grain)), grain_wall_(std::move(grain_wall)) {}

void DemWorld::Save(std::ostream& out) const {
  out.write(kMagic, sizeof(kMagic));
  Put(out, grain_grain_);
  Put(out, grain_wall_);
  PutOptional(out, grain_plate_);
  Put(out, container_);
  Put(out, settings_);
  PutOptional(out, plate_);
  Put(out, plate_loads_);
  Put(out, step_);
  Put(out, rebuilds_);
  Put(out, max_radius_);
  Put(out, first_build_);
  PutParticles(out, p_);
  PutVector(out, nl_start_);
  PutVector(out, nl_j_);
  PutVector(out, nl_hist_);
  PutVector(out, nl_touch_);
  PutVector(out, x_at_build_);
  PutVector(out, wall_slot_);
  PutVector(out, wall_hist_);
  PutVector(out, plate_hist_);
  PutVector(out, plate_touch_);
  PutVector(out, block_lo_);
  PutVector(out, block_hi_);
  PutVector(out, force_);
  PutVector(out, torque_);
  PutVector(out, external_);
  if (!out) throw std::runtime_error("DEM checkpoint: write failed");
}

DemWorld DemWorld::Load(std::istream& in) {
  char magic[sizeof(kMagic)];
  in.read(magic, sizeof(magic));
  if (!in || std::memcmp(magic, kMagic, sizeof(kMagic)) != 0)
    throw std::runtime_error("not a granular_hopper DEM checkpoint");
  ContactModel gg = GetRaw<ContactModel>(in, "grain-grain law");
  ContactModel gw = GetRaw<ContactModel>(in, "grain-wall law");
  DemWorld w(std::move(gg), std::move(gw));
  w.grain_plate_ = GetOptional<ContactModel>(in, "grain-plate law");
  w.container_ = GetRaw<Container>(in, "container");
  Get(in, &w.settings_, "settings");
  w.plate_ = GetOptional<Plate>(in, "plate");
  w.plate_loads_ = GetRaw<PlateLoads>(in, "plate loads");
  Get(in, &w.step_, "step");
  Get(in, &w.rebuilds_, "rebuilds");
  Get(in, &w.max_radius_, "largest radius");
  Get(in, &w.first_build_, "first build");
  GetParticles(in, &w.p_);
  GetVector(in, &w.nl_start_, "neighbour list");
  GetVector(in, &w.nl_j_, "neighbour list");
  GetVector(in, &w.nl_hist_, "contact histories");
  GetVector(in, &w.nl_touch_, "contact flags");
  GetVector(in, &w.x_at_build_, "positions at the last rebuild");
  GetVector(in, &w.wall_slot_, "wall slots");
  GetVector(in, &w.wall_hist_, "wall histories");
  GetVector(in, &w.plate_hist_, "plate histories");
  GetVector(in, &w.plate_touch_, "plate flags");
  GetVector(in, &w.block_lo_, "thread blocks");
  GetVector(in, &w.block_hi_, "thread blocks");
  GetVector(in, &w.force_, "forces");
  GetVector(in, &w.torque_, "torques");
  GetVector(in, &w.external_, "external forces");
  const std::size_t n = w.p_.size();
  if (n == 0 || w.force_.size() != n || w.torque_.size() != n || w.x_at_build_.size() != n ||
      w.nl_start_.size() != n + 1 || w.settings_.threads < 1 ||
      w.block_lo_.size() != static_cast<std::size_t>(w.settings_.threads) + 1)
    throw std::runtime_error("DEM checkpoint: inconsistent state");
  w.AllocateScratch();
  return w;
}

}  // namespace granular_hopper::dem
