// Typed, range-checked reads of a node's private parameters; errors name the parameter, value and range.
#pragma once

#include <set>
#include <string>
#include <vector>

#include <ros/node_handle.h>

#include "granular_hopper/core/errors.h"

namespace granular_hopper_ros {

namespace core = granular_hopper::core;

/// Each throws core::ConfigError naming the fully resolved parameter when it has the wrong type or range.
double GetDouble(const ros::NodeHandle& pnh, const std::string& key, double fallback, const core::Interval& range,
                 const std::string& unit);
int GetInt(const ros::NodeHandle& pnh, const std::string& key, int fallback, int min_value, int max_value);
bool GetBool(const ros::NodeHandle& pnh, const std::string& key, bool fallback);
std::string GetString(const ros::NodeHandle& pnh, const std::string& key, const std::string& fallback,
                      bool allow_empty);
/// Absent: empty vector. Present: a list of numbers (ints accepted).
std::vector<double> GetDoubleList(const ros::NodeHandle& pnh, const std::string& key);

/// Throws core::ConfigError for a private parameter of this node that is not in known (a typo such as
/// ~angel_deg must not silently fall back to a default). Sub-keys of a known key are accepted.
void RejectUnknownParams(const ros::NodeHandle& pnh, const std::set<std::string>& known);

}  // namespace granular_hopper_ros
