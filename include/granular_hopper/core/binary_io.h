// Raw binary records for checkpoints of long runs: each value with its size in front, so that a stream of another
// build (or a truncated one) is refused by name instead of being misread. Only for plain data: doubles, integers,
// bools, enums, fixed-size Eigen vectors and structs of them, nothing that owns memory or points somewhere
// (fixed-size Eigen types are not std::is_trivially_copyable by the letter, so that cannot be asserted).
#pragma once

#include <cstdint>
#include <istream>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace granular_hopper::core {

template <typename T>
void PutRecord(std::ostream& out, const T& v) {
  const std::uint32_t size = sizeof(T);
  out.write(reinterpret_cast<const char*>(&size), sizeof(size));
  out.write(reinterpret_cast<const char*>(&v), sizeof(T));
}

/// One record of `size` bytes into dst, after checking the size written before it; what names it in errors.
inline void GetRecordBytes(std::istream& in, void* dst, std::uint32_t size, const char* what) {
  std::uint32_t written = 0;
  in.read(reinterpret_cast<char*>(&written), sizeof(written));
  if (!in || written != size) {
    throw std::runtime_error(std::string("checkpoint: ") + what + " unreadable (a record of " +
                             std::to_string(written) + " bytes where " + std::to_string(size) +
                             " were expected: truncated, or another build's)");
  }
  in.read(reinterpret_cast<char*>(dst), size);
  if (!in) throw std::runtime_error(std::string("checkpoint: ") + what + " truncated");
}

template <typename T>
void GetRecord(std::istream& in, T* v, const char* what) {
  GetRecordBytes(in, v, sizeof(T), what);
}

/// A T without a default constructor, read into raw storage and copied out.
template <typename T>
T GetRawRecord(std::istream& in, const char* what) {
  alignas(T) unsigned char buf[sizeof(T)];
  GetRecordBytes(in, buf, sizeof(T), what);
  return *reinterpret_cast<const T*>(buf);
}

template <typename T, typename A>
void PutVectorRecord(std::ostream& out, const std::vector<T, A>& v) {
  const std::uint64_t n = v.size();
  const std::uint32_t size = sizeof(T);
  out.write(reinterpret_cast<const char*>(&n), sizeof(n));
  out.write(reinterpret_cast<const char*>(&size), sizeof(size));
  if (n) out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
}

template <typename T, typename A>
void GetVectorRecord(std::istream& in, std::vector<T, A>* v, const char* what) {
  std::uint64_t n = 0;
  std::uint32_t size = 0;
  in.read(reinterpret_cast<char*>(&n), sizeof(n));
  in.read(reinterpret_cast<char*>(&size), sizeof(size));
  if (!in || size != sizeof(T) || n > (1ULL << 36)) {
    throw std::runtime_error(std::string("checkpoint: ") + what + " unreadable (" + std::to_string(n) +
                             " elements of " + std::to_string(size) + " bytes where elements of " +
                             std::to_string(sizeof(T)) + " bytes, at most 2^36, were expected: truncated, or " +
                             "another build's)");
  }
  v->resize(n);
  if (n) in.read(reinterpret_cast<char*>(v->data()), static_cast<std::streamsize>(n * sizeof(T)));
  if (!in) throw std::runtime_error(std::string("checkpoint: ") + what + " truncated");
}

template <typename T>
void PutOptionalRecord(std::ostream& out, const std::optional<T>& v) {
  PutRecord(out, static_cast<std::uint8_t>(v.has_value()));
  if (v) PutRecord(out, *v);
}

template <typename T>
std::optional<T> GetOptionalRecord(std::istream& in, const char* what) {
  std::uint8_t has = 0;
  GetRecord(in, &has, what);
  if (!has) return std::nullopt;
  return GetRawRecord<T>(in, what);
}

/// A string as its length and bytes (at most max_size, else the stream is refused).
inline void PutStringRecord(std::ostream& out, const std::string& s) {
  const std::uint64_t n = s.size();
  out.write(reinterpret_cast<const char*>(&n), sizeof(n));
  out.write(s.data(), static_cast<std::streamsize>(s.size()));
}

inline std::string GetStringRecord(std::istream& in, const char* what, std::uint64_t max_size = 1u << 20) {
  std::uint64_t n = 0;
  in.read(reinterpret_cast<char*>(&n), sizeof(n));
  if (!in || n > max_size)
    throw std::runtime_error(std::string("checkpoint: ") + what + " unreadable (truncated, or another build's)");
  std::string s(n, '\0');
  in.read(s.data(), static_cast<std::streamsize>(n));
  if (!in) throw std::runtime_error(std::string("checkpoint: ") + what + " truncated");
  return s;
}

}  // namespace granular_hopper::core
