// Config mutants: every scalar of the shipped configs replaced, one at a time, by values a typo or a broken tool
// writes (wrong type, NaN, infinities, huge, negative, zero). Loading must never crash or throw anything but a
// ConfigError, and a refusal must name the key it refuses. Prints the counts.
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/yaml_reader.h"
#include "granular_hopper/plate_scenario.h"
#include "granular_hopper/robot_scenario.h"

namespace granular_hopper {
namespace {

const std::string kSource = GRANULAR_HOPPER_SOURCE_DIR;

struct Leaf {
  std::vector<std::string> path;  // keys (and list indices as "[i]") from the root
  std::string Key() const { return path.back(); }
};

void CollectLeaves(const YAML::Node& n, std::vector<std::string>& path, std::vector<Leaf>& out) {
  if (n.IsMap()) {
    for (const auto& kv : n) {
      path.push_back(kv.first.Scalar());
      CollectLeaves(kv.second, path, out);
      path.pop_back();
    }
  } else if (n.IsSequence()) {
    // A list is mutated whole (its entries are numbers of one key) and, for lists of maps, entry by entry.
    bool maps = n.size() > 0 && n[0].IsMap();
    if (!maps) {
      out.push_back({path});
      return;
    }
    for (std::size_t i = 0; i < n.size(); ++i) {
      path.push_back("[" + std::to_string(i) + "]");
      CollectLeaves(n[i], path, out);
      path.pop_back();
    }
  } else if (n.IsScalar()) {
    out.push_back({path});
  }
}

// The map holding the leaf. (yaml-cpp's Node::operator= writes into the node it refers to: reset() rebinds.)
YAML::Node At(YAML::Node root, const std::vector<std::string>& path) {
  YAML::Node n = root;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const std::string& k = path[i];
    const YAML::Node next = k.front() == '[' ? n[std::stoul(k.substr(1))] : n[k];
    n.reset(next);
  }
  return n;
}

struct Counts {
  int tried = 0, accepted = 0, refused_named = 0, refused_unnamed = 0, crashed = 0;
  std::vector<std::string> unnamed;
  std::vector<std::string> accepted_values;
};

// Loads every mutant of `file` with `load`; the refusal must name the mutated key.
Counts Fuzz(const std::string& file, const std::function<void(const YAML::Node&)>& load) {
  const YAML::Node original = core::LoadYamlFile(file);
  std::vector<Leaf> leaves;
  std::vector<std::string> path;
  CollectLeaves(original, path, leaves);
  const std::vector<std::string> values = {"not_a_number", ".nan", ".inf", "-.inf", "1e300", "-1e300", "-1", "0"};
  Counts c;
  for (const Leaf& leaf : leaves) {
    if (leaf.Key() == "urdf" || leaf.Key() == "cache_dir") continue;  // paths: a missing file is its own test
    for (const std::string& v : values) {
      YAML::Node root = YAML::Clone(original);
      At(root, leaf.path)[leaf.Key()] = v;
      ++c.tried;
      try {
        load(root);
        ++c.accepted;
        c.accepted_values.push_back(leaf.Key() + " = " + v);
      } catch (const core::ConfigError& e) {
        const std::string m = e.what();
        if (m.find(leaf.Key()) != std::string::npos) {
          ++c.refused_named;
        } else {
          ++c.refused_unnamed;
          c.unnamed.push_back(leaf.Key() + " = " + v + ": " + m);
        }
      } catch (const std::exception& e) {
        ++c.crashed;
        ADD_FAILURE() << file << ": " << leaf.Key() << " = " << v << " threw a non-config error: " << e.what();
      }
    }
  }
  std::printf(
      "[ measure  ] %s: %d mutants, %d accepted, %d refused naming the key, %d refused without it, %d other "
      "errors\n",
      file.substr(kSource.size() + 1).c_str(), c.tried, c.accepted, c.refused_named, c.refused_unnamed, c.crashed);
  std::string accepted;
  for (const std::string& a : c.accepted_values) accepted += (accepted.empty() ? "" : ", ") + a;
  std::printf("[ measure  ]   accepted: %s\n", accepted.c_str());
  return c;
}

void LoadPlate(const YAML::Node& root) { LoadPlateScenario(root, "mutant"); }
void LoadRobot(const YAML::Node& root) { LoadRobotScenario(root, "mutant", kSource + "/config"); }

TEST(ConfigFuzz, EveryShippedConfigRefusesEveryBadValueByItsKey) {
  for (const auto& [file, load] :
       {std::pair<std::string, void (*)(const YAML::Node&)>{"/config/plate_rom.yaml", LoadPlate},
        {"/config/robot_rom.yaml", LoadRobot},
        {"/config/dem_quick.yaml", LoadPlate},
        {"/config/robot_dem.yaml", LoadRobot}}) {
    const Counts c = Fuzz(kSource + file, load);
    EXPECT_GT(c.tried, 100) << file;
    EXPECT_EQ(c.crashed, 0) << file;
    EXPECT_GT(c.refused_named, c.tried / 2) << file;
    for (const std::string& u : c.unnamed) ADD_FAILURE() << file << ": refused without its key: " << u;
    // Every key has a finite range: only 0 and -1 can be real values (no damping, a gear of -1, ...).
    for (const std::string& a : c.accepted_values) {
      const std::string v = a.substr(a.find(" = ") + 3);
      EXPECT_TRUE(v == "0" || v == "-1") << file << ": accepted " << a;
    }
  }
}

}  // namespace
}  // namespace granular_hopper
