#include "granular_hopper/core/yaml_reader.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace granular_hopper::core {
namespace {

std::string Describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "null";
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list";
  return "a mapping";
}

std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

}  // namespace

YamlReader::YamlReader(const YAML::Node& node, std::string path) : node_(node), path_(std::move(path)) {
  if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap()) {
    throw ConfigError("config '" + (path_.empty() ? std::string("<root>") : path_) + "' is " + Describe(node_) +
                      "; expected a mapping of keys");
  }
}

std::string YamlReader::KeyPath(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

bool YamlReader::Has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

YAML::Node YamlReader::Get(const std::string& key) {
  known_.insert(key);
  if (!node_.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  return node_[key];
}

double YamlReader::ToNumber(const YAML::Node& node, const std::string& key_path) const {
  if (!node.IsScalar()) {
    throw ConfigError("config '" + key_path + "' is " + Describe(node) + "; expected a number");
  }
  const std::string& text = node.Scalar();
  // yaml-cpp converts "true" or "" poorly; accept only what strtod reads completely (plus YAML's .inf/.nan).
  double value = 0.0;
  if (text == ".nan" || text == ".NaN" || text == ".NAN") {
    value = std::numeric_limits<double>::quiet_NaN();
  } else if (text == ".inf" || text == "+.inf" || text == ".Inf") {
    value = std::numeric_limits<double>::infinity();
  } else if (text == "-.inf" || text == "-.Inf") {
    value = -std::numeric_limits<double>::infinity();
  } else {
    char* end = nullptr;
    value = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size()) {
      throw ConfigError("config '" + key_path + "' is '" + text + "'; expected a number");
    }
  }
  return value;
}

double YamlReader::Number(const std::string& key, const Interval& range, const std::string& unit) {
  const YAML::Node n = Get(key);
  if (!n.IsDefined() || n.IsNull()) {
    throw ConfigError("config '" + KeyPath(key) + "' is missing; expected a number in " + range.ToString() +
                      (unit.empty() ? "" : " " + unit));
  }
  const double v = ToNumber(n, KeyPath(key));
  try {
    RequireIn("config '" + KeyPath(key) + "'", v, range, unit);
  } catch (const InvalidArgument& e) {
    throw ConfigError(e.what());
  }
  return v;
}

double YamlReader::Number(const std::string& key, double fallback, const Interval& range, const std::string& unit) {
  if (!Has(key)) {
    known_.insert(key);
    return fallback;
  }
  return Number(key, range, unit);
}

std::int64_t YamlReader::Integer(const std::string& key, std::int64_t fallback, std::int64_t lo, std::int64_t hi) {
  if (!Has(key)) {
    known_.insert(key);
    return fallback;
  }
  const double v = Number(key, Interval::Closed(static_cast<double>(lo), static_cast<double>(hi)), "");
  if (v != std::floor(v)) {
    throw ConfigError("config '" + KeyPath(key) + "' = " + FormatNumber(v) + " is not a whole number");
  }
  return static_cast<std::int64_t>(v);
}

bool YamlReader::Bool(const std::string& key, bool fallback) {
  const YAML::Node n = Get(key);
  if (!n.IsDefined() || n.IsNull()) return fallback;
  if (n.IsScalar()) {
    const std::string& s = n.Scalar();
    if (s == "true" || s == "True" || s == "TRUE") return true;
    if (s == "false" || s == "False" || s == "FALSE") return false;
  }
  throw ConfigError("config '" + KeyPath(key) + "' is " + Describe(n) + "; expected true or false");
}

std::string YamlReader::String(const std::string& key, const std::string& fallback,
                               const std::vector<std::string>& allowed) {
  const YAML::Node n = Get(key);
  if (!n.IsDefined() || n.IsNull()) return fallback;
  std::string choices;
  for (const auto& a : allowed) choices += (choices.empty() ? "" : ", ") + a;
  if (!n.IsScalar()) {
    throw ConfigError("config '" + KeyPath(key) + "' is " + Describe(n) + "; expected one of: " + choices);
  }
  const std::string v = n.Scalar();
  if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
    throw ConfigError("config '" + KeyPath(key) + "' is '" + v + "'; expected one of: " + choices);
  }
  return v;
}

std::vector<double> YamlReader::NumberList(const std::string& key, const Interval& range, const std::string& unit) {
  const YAML::Node n = Get(key);
  if (!n.IsDefined() || n.IsNull() || !n.IsSequence()) {
    throw ConfigError("config '" + KeyPath(key) + "' is " + Describe(n) + "; expected a list of numbers");
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string p = KeyPath(key) + "[" + std::to_string(i) + "]";
    const double v = ToNumber(n[i], p);
    try {
      RequireIn("config '" + p + "'", v, range, unit);
    } catch (const InvalidArgument& e) {
      throw ConfigError(e.what());
    }
    out.push_back(v);
  }
  return out;
}

YamlReader YamlReader::Child(const std::string& key) { return YamlReader(Get(key), KeyPath(key)); }

std::vector<YamlReader> YamlReader::ChildList(const std::string& key) {
  const YAML::Node n = Get(key);
  std::vector<YamlReader> out;
  if (!n.IsDefined() || n.IsNull()) return out;
  if (!n.IsSequence()) {
    throw ConfigError("config '" + KeyPath(key) + "' is " + Describe(n) + "; expected a list of mappings");
  }
  for (std::size_t i = 0; i < n.size(); ++i) out.emplace_back(n[i], KeyPath(key) + "[" + std::to_string(i) + "]");
  return out;
}

std::vector<std::string> YamlReader::StringList(const std::string& key, const std::vector<std::string>& fallback,
                                                const std::vector<std::string>& allowed) {
  const YAML::Node n = Get(key);
  if (!n.IsDefined() || n.IsNull()) return fallback;
  std::string choices;
  for (const auto& a : allowed) choices += (choices.empty() ? "" : ", ") + a;
  if (!n.IsSequence()) {
    throw ConfigError("config '" + KeyPath(key) + "' is " + Describe(n) + "; expected a list of strings" +
                      (choices.empty() ? "" : " from: " + choices));
  }
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string p = KeyPath(key) + "[" + std::to_string(i) + "]";
    if (!n[i].IsScalar()) throw ConfigError("config '" + p + "' is " + Describe(n[i]) + "; expected a string");
    const std::string v = n[i].Scalar();
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
      throw ConfigError("config '" + p + "' is '" + v + "'; expected one of: " + choices);
    }
    out.push_back(v);
  }
  return out;
}

void YamlReader::RejectUnknownKeys() const {
  if (!node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    if (known_.count(key)) continue;
    std::string accepted, closest;
    std::size_t best = 3;  // suggest only near misses
    for (const auto& k : known_) {
      accepted += (accepted.empty() ? "" : ", ") + k;
      const std::size_t d = EditDistance(key, k);
      if (d < best) best = d, closest = k;
    }
    throw ConfigError("config '" + KeyPath(key) + "' is not a known key" +
                      (closest.empty() ? "" : " (did you mean '" + closest + "'?)") + "; accepted keys in '" +
                      (path_.empty() ? std::string("<root>") : path_) + "': " + accepted);
  }
}

namespace {
// YAML leaves a key written twice to the parser (yaml-cpp keeps both, and a lookup finds the first): one of the two
// values would be dropped without a word, so a duplicate is an error naming it.
void RejectDuplicateKeys(const YAML::Node& node, const std::string& path, const std::string& source_name) {
  if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      RejectDuplicateKeys(node[i], path + "[" + std::to_string(i) + "]", source_name);
    }
    return;
  }
  if (!node.IsMap()) return;
  std::set<std::string> seen;
  for (const auto& kv : node) {
    const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : "?";
    const std::string key_path = path.empty() ? key : path + "." + key;
    if (!seen.insert(key).second) {
      throw ConfigError("config '" + key_path + "' is written twice in " + source_name + " (line " +
                        std::to_string(kv.first.Mark().line + 1) + "); expected each key once");
    }
    RejectDuplicateKeys(kv.second, key_path, source_name);
  }
}
}  // namespace

YAML::Node ParseYaml(const std::string& text, const std::string& source_name) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError("cannot parse YAML from " + source_name + " (line " + std::to_string(e.mark.line + 1) +
                      "): " + e.msg);
  }
  if (!root.IsDefined() || root.IsNull()) {
    throw ConfigError(source_name + " holds no YAML (it is empty or only comments); expected a mapping of keys");
  }
  RejectDuplicateKeys(root, "", source_name);
  return root;
}

YAML::Node LoadYamlFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw ConfigError("config file '" + path + "' is a directory; expected a YAML file");
  }
  std::ifstream in(path);
  if (!in) throw ConfigError("cannot read config file '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseYaml(ss.str(), "'" + path + "'");
}

YAML::Node YamlNumber(double value) { return YAML::Node(FormatNumber(value)); }

YAML::Node YamlNumberList(const std::vector<double>& values) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (double v : values) n.push_back(YamlNumber(v));
  n.SetStyle(YAML::EmitterStyle::Flow);
  return n;
}

std::string EmitYaml(const YAML::Node& node) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << node;
  return out.c_str();
}

}  // namespace granular_hopper::core
