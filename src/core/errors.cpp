#include "granular_hopper/core/errors.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace granular_hopper::core {

bool Interval::Contains(double value) const {
  if (std::isnan(value)) return false;
  const bool above = lo_open ? value > lo : value >= lo;
  const bool below = hi_open ? value < hi : value <= hi;
  return above && below;
}

std::string Interval::ToString() const {
  return std::string(lo_open ? "(" : "[") + FormatNumber(lo) + ", " + FormatNumber(hi) + (hi_open ? ")" : "]");
}

std::string FormatNumber(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  // The shortest %g form that parses back to the same double.
  char buf[32];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof(buf), "%.*g", precision, value);
    if (std::strtod(buf, nullptr) == value) break;
  }
  return buf;
}

std::string FormatCount(double count) {
  if (!(std::abs(count) <= 1e15)) return FormatNumber(count);
  return std::to_string(static_cast<long long>(std::llround(count)));
}

std::string FormatShort(double value, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*g", digits, value);
  return buf;
}

void RequireIn(const std::string& name, double value, const Interval& range, const std::string& unit) {
  if (range.Contains(value)) return;
  const std::string u = unit.empty() ? "" : " " + unit;
  throw InvalidArgument(name + " = " + FormatNumber(value) + u + " is out of range: expected " + range.ToString() + u);
}

}  // namespace granular_hopper::core
