// Exceptions and argument checks of the ROS-free core.
//
// Every check names the quantity, the bad value, its unit and the allowed range, in the style of Drake's
// CoulombFriction, so a node can log the message as is and a user knows what to change.
#pragma once

#include <limits>
#include <stdexcept>
#include <string>

namespace granular_hopper::core {

/// A parameter, command or input value outside what the core accepts.
class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// A configuration file or parameter tree that cannot be used (unknown key, wrong type, bad value).
class ConfigError : public InvalidArgument {
 public:
  using InvalidArgument::InvalidArgument;
};

/// A simulation that cannot go on (unstable step, NaN state); the message names the step and the cause.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A closed or open interval on the real line, printed as "(0, 90]" or "[0, inf)".
struct Interval {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = true;
  bool hi_open = true;

  static Interval Positive() { return {0.0, std::numeric_limits<double>::infinity(), true, true}; }
  static Interval NonNegative() { return {0.0, std::numeric_limits<double>::infinity(), false, true}; }
  static Interval Closed(double lo, double hi) { return {lo, hi, false, false}; }
  static Interval OpenClosed(double lo, double hi) { return {lo, hi, true, false}; }
  static Interval Any() { return {}; }

  /// False for NaN, whatever the bounds.
  bool Contains(double value) const;
  std::string ToString() const;
};

/// Shortest text that reads back to the same double ("0.1", "1e-05", "nan").
std::string FormatNumber(double value);
/// For people, not round trips: `digits` significant digits ("8.221e-06").
std::string FormatShort(double value, int digits = 4);
/// A count of things (steps, samples) in plain digits, as FormatNumber beyond 1e15 or if not finite.
std::string FormatCount(double count);

/// Throws InvalidArgument "<name> = <value> <unit> is out of range: expected <range> <unit>" unless the value
/// (finite or not) lies in the range. Infinite bounds reject infinities, so every check also rejects NaN and inf.
void RequireIn(const std::string& name, double value, const Interval& range, const std::string& unit = "");

/// Runs a check that reports under its own name (a contact law's "MindlinTangential friction") and rethrows its
/// InvalidArgument under `key`, the name the caller's value goes by ("grain wall_friction"), the check's words after.
template <typename F>
void CheckAs(const std::string& key, F&& check) {
  try {
    check();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(key + ": " + e.what());
  }
}

}  // namespace granular_hopper::core
