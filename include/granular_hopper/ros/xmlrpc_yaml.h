// The parameter server's XmlRpc tree as YAML, so the core's strict config loader checks rosparam input too.
#pragma once

#include <xmlrpcpp/XmlRpcValue.h>
#include <yaml-cpp/yaml.h>

namespace granular_hopper_ros {

YAML::Node ToYaml(const XmlRpc::XmlRpcValue& value);

}  // namespace granular_hopper_ros
