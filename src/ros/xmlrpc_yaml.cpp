#include "granular_hopper/ros/xmlrpc_yaml.h"

#include "granular_hopper/core/errors.h"

namespace granular_hopper_ros {

YAML::Node ToYaml(const XmlRpc::XmlRpcValue& value) {
  // XmlRpcValue's accessors are non-const; the copy is cheap next to loading a config.
  XmlRpc::XmlRpcValue v = value;
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return YAML::Node(static_cast<bool>(v) ? "true" : "false");
    case XmlRpc::XmlRpcValue::TypeInt:
      return YAML::Node(std::to_string(static_cast<int>(v)));
    case XmlRpc::XmlRpcValue::TypeDouble:
      return YAML::Node(granular_hopper::core::FormatNumber(static_cast<double>(v)));
    case XmlRpc::XmlRpcValue::TypeString:
      return YAML::Node(static_cast<std::string>(v));
    case XmlRpc::XmlRpcValue::TypeArray: {
      YAML::Node n(YAML::NodeType::Sequence);
      for (int i = 0; i < v.size(); ++i) n.push_back(ToYaml(v[i]));
      return n;
    }
    case XmlRpc::XmlRpcValue::TypeStruct: {
      YAML::Node n(YAML::NodeType::Map);
      for (auto it = v.begin(); it != v.end(); ++it) n[it->first] = ToYaml(it->second);
      return n;
    }
    default:
      return YAML::Node(YAML::NodeType::Null);
  }
}

}  // namespace granular_hopper_ros
