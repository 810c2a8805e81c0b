#include "granular_hopper/ros/params.h"

#include <ros/param.h>
#include <xmlrpcpp/XmlRpcValue.h>

namespace granular_hopper_ros {
namespace {

std::string TypeName(XmlRpc::XmlRpcValue& v) {
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return "a boolean";
    case XmlRpc::XmlRpcValue::TypeInt:
      return "an integer";
    case XmlRpc::XmlRpcValue::TypeDouble:
      return "a number";
    case XmlRpc::XmlRpcValue::TypeString:
      return "the string '" + static_cast<std::string>(v) + "'";
    case XmlRpc::XmlRpcValue::TypeArray:
      return "a list";
    case XmlRpc::XmlRpcValue::TypeStruct:
      return "a mapping";
    default:
      return "an unsupported value";
  }
}

bool AsDouble(XmlRpc::XmlRpcValue& v, double* out) {
  if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble)
    *out = static_cast<double>(v);
  else if (v.getType() == XmlRpc::XmlRpcValue::TypeInt)
    *out = static_cast<int>(v);
  else
    return false;
  return true;
}

}  // namespace

double GetDouble(const ros::NodeHandle& pnh, const std::string& key, double fallback, const core::Interval& range,
                 const std::string& unit) {
  XmlRpc::XmlRpcValue v;
  if (!pnh.getParam(key, v)) return fallback;
  double d = 0.0;
  const std::string name = "parameter " + pnh.resolveName(key);
  if (!AsDouble(v, &d)) throw core::ConfigError(name + " is " + TypeName(v) + "; expected a number");
  try {
    core::RequireIn(name, d, range, unit);
  } catch (const core::InvalidArgument& e) {
    throw core::ConfigError(e.what());
  }
  return d;
}

bool GetBool(const ros::NodeHandle& pnh, const std::string& key, bool fallback) {
  XmlRpc::XmlRpcValue v;
  if (!pnh.getParam(key, v)) return fallback;
  if (v.getType() != XmlRpc::XmlRpcValue::TypeBoolean) {
    throw core::ConfigError("parameter " + pnh.resolveName(key) + " is " + TypeName(v) + "; expected true or false");
  }
  return static_cast<bool>(v);
}

int GetInt(const ros::NodeHandle& pnh, const std::string& key, int fallback, int min_value, int max_value) {
  XmlRpc::XmlRpcValue v;
  if (!pnh.getParam(key, v)) return fallback;
  const std::string name = "parameter " + pnh.resolveName(key);
  if (v.getType() != XmlRpc::XmlRpcValue::TypeInt) {
    throw core::ConfigError(name + " is " + TypeName(v) + "; expected an integer");
  }
  const int i = static_cast<int>(v);
  if (i < min_value || i > max_value) {
    throw core::ConfigError(name + " = " + std::to_string(i) + " is out of range: expected [" +
                            std::to_string(min_value) + ", " + std::to_string(max_value) + "]");
  }
  return i;
}

std::string GetString(const ros::NodeHandle& pnh, const std::string& key, const std::string& fallback,
                      bool allow_empty) {
  XmlRpc::XmlRpcValue v;
  if (!pnh.getParam(key, v)) return fallback;
  const std::string name = "parameter " + pnh.resolveName(key);
  if (v.getType() != XmlRpc::XmlRpcValue::TypeString) {
    throw core::ConfigError(name + " is " + TypeName(v) + "; expected a string");
  }
  const std::string s = static_cast<std::string>(v);
  if (s.empty() && !allow_empty) throw core::ConfigError(name + " is empty; expected a non-empty string");
  return s;
}

std::vector<double> GetDoubleList(const ros::NodeHandle& pnh, const std::string& key) {
  XmlRpc::XmlRpcValue v;
  if (!pnh.getParam(key, v)) return {};
  const std::string name = "parameter " + pnh.resolveName(key);
  if (v.getType() != XmlRpc::XmlRpcValue::TypeArray) {
    throw core::ConfigError(name + " is " + TypeName(v) + "; expected a list of numbers");
  }
  std::vector<double> out;
  for (int i = 0; i < v.size(); ++i) {
    double d = 0.0;
    if (!AsDouble(v[i], &d)) {
      throw core::ConfigError(name + "[" + std::to_string(i) + "] is " + TypeName(v[i]) + "; expected a number");
    }
    out.push_back(d);
  }
  return out;
}

void RejectUnknownParams(const ros::NodeHandle& pnh, const std::set<std::string>& known) {
  std::vector<std::string> names;
  if (!ros::param::getParamNames(names)) return;  // master unreachable: nothing to check against
  const std::string prefix = pnh.getNamespace() + "/";
  for (const std::string& full : names) {
    if (full.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = full.substr(prefix.size());
    const std::string top = rest.substr(0, rest.find('/'));
    if (known.count(top)) continue;
    std::string accepted;
    for (const auto& k : known) accepted += (accepted.empty() ? "" : ", ") + k;
    throw core::ConfigError("parameter " + prefix + top + " is not a parameter of this node; accepted: " + accepted);
  }
}

}  // namespace granular_hopper_ros
