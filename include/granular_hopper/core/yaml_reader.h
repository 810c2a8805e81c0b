// Strict reading of YAML configuration: every key is checked.
//
// A YamlReader wraps one mapping. Each read names the key it consumed; RejectUnknownKeys() then throws for
// any key nobody asked for (a typo in a config file must not silently fall back to a default). Errors name
// the full key path, the offending value and the expected type or range.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::core {

class YamlReader {
 public:
  /// node must be a mapping (or null/undefined, read as an empty mapping). path is the key path for messages.
  YamlReader(const YAML::Node& node, std::string path);

  bool Has(const std::string& key) const;

  /// Required number.
  double Number(const std::string& key, const Interval& range, const std::string& unit);
  /// Optional number: returns fallback when the key is absent.
  double Number(const std::string& key, double fallback, const Interval& range, const std::string& unit);
  /// Optional whole number within [lo, hi] ("2.5" is an error, "1e4" is fine).
  std::int64_t Integer(const std::string& key, std::int64_t fallback, std::int64_t lo, std::int64_t hi);
  bool Bool(const std::string& key, bool fallback);
  /// Optional string that must be one of allowed (when allowed is non-empty).
  std::string String(const std::string& key, const std::string& fallback, const std::vector<std::string>& allowed);
  /// Required sequence of numbers, each in range.
  std::vector<double> NumberList(const std::string& key, const Interval& range, const std::string& unit);
  /// Sub-mapping; absent keys give an empty mapping, so all of its reads fall back to their defaults.
  YamlReader Child(const std::string& key);
  /// Optional sequence of mappings (absent: none), one reader each, named key[i] in messages.
  std::vector<YamlReader> ChildList(const std::string& key);
  /// Optional sequence of strings (absent: fallback), each one of allowed when allowed is non-empty.
  std::vector<std::string> StringList(const std::string& key, const std::vector<std::string>& fallback,
                                      const std::vector<std::string>& allowed);

  /// Throws ConfigError naming the first key not read, with the accepted keys and the closest one.
  void RejectUnknownKeys() const;

  const std::string& path() const { return path_; }
  std::string KeyPath(const std::string& key) const;

 private:
  YAML::Node Get(const std::string& key);
  double ToNumber(const YAML::Node& node, const std::string& key_path) const;

  YAML::Node node_;
  std::string path_;
  std::set<std::string> known_;
};

/// Runs a check (or a constructor that validates) and reports an InvalidArgument it throws under the config key the
/// checked values came from; a ConfigError already names its key and passes through.
template <typename F>
auto UnderKey(const std::string& key, F&& make) -> decltype(make()) {
  try {
    return make();
  } catch (const ConfigError&) {
    throw;
  } catch (const InvalidArgument& e) {
    throw ConfigError("config '" + key + "': " + e.what());
  }
}

/// Parses YAML text; a syntax error becomes ConfigError naming source and line.
YAML::Node ParseYaml(const std::string& text, const std::string& source_name);
/// Loads a YAML file; an unreadable file or a syntax error becomes ConfigError naming the file (and line).
YAML::Node LoadYamlFile(const std::string& path);
/// A number as the shortest text that reads back exactly, so that emitted YAML is both clean and lossless.
YAML::Node YamlNumber(double value);
/// A flow-style list of such numbers.
YAML::Node YamlNumberList(const std::vector<double>& values);

/// Emits YAML with doubles written to full precision, so that parsing the text gives back the same values.
std::string EmitYaml(const YAML::Node& node);

}  // namespace granular_hopper::core
