// hop_conceal: "real" recordings from a truth model with one effect more than the model the diagnosis is given,
// the effect concealed, and the ground truth in a sidecar the diagnosis never reads.
//   rosrun granular_hopper hop_conceal --case NAME|all|robot --out DIR [--base CONFIG.yaml] [--realism LAYER,...]
// Writes DIR/<case>/trial_<k>.bag (a robot case: hop_<k>.bag), DIR/<case>/model.yaml (what to diagnose against) and
// DIR/<case>/truth.yaml.
#include <cstdio>
#include <string>
#include <vector>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/diagnosis/concealed.h"
#include "granular_hopper/ros/recording_bag.h"
#include "tool_args.h"

namespace {

using namespace granular_hopper;

int Usage(const char* why) {
  if (why) std::fprintf(stderr, "hop_conceal: %s\n", why);
  std::string names, hops, layers;
  for (const auto& n : diagnosis::ConcealedCaseNames()) names += " " + n;
  for (const auto& n : diagnosis::HopCaseNames()) hops += " " + n;
  for (const auto& l : diagnosis::RealismTable()) layers += std::string("\n    ") + l.name + ": " + l.what;
  std::fprintf(stderr,
               "usage: hop_conceal --case NAME|all|robot --out DIR [--base CONFIG.yaml] [--realism LAYER,...|all]\n"
               "  --base: the scenario the cases are built on (default config/plate_rom.yaml for plate cases,\n"
               "          config/robot_rom.yaml for robot cases)\n"
               "  --realism: deliver the motion capture as a real rig does (the case's truth.yaml lists them):%s\n"
               "  plate cases (all):%s\n  robot cases (robot):%s\n",
               layers.c_str(), names.c_str(), hops.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string which, out_dir, base_path;
  std::vector<diagnosis::Realism> realism;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (tools::IsRosRemapArg(a)) continue;
      auto value = [&] { return tools::NextArg(argc, argv, i); };
      if (a == "--case")
        which = value();
      else if (a == "--out")
        out_dir = value();
      else if (a == "--base")
        base_path = value();
      else if (a == "--realism")
        realism = diagnosis::ParseRealism(value());
      else if (a == "-h" || a == "--help") {
        Usage(nullptr);
        return 0;
      } else
        return Usage(("unknown argument '" + a + "'").c_str());
    }
    if (which.empty()) return Usage("--case is required");
    if (out_dir.empty()) return Usage("--out is required");
    const std::vector<std::string> names = which == "all"     ? diagnosis::ConcealedCaseNames()
                                           : which == "robot" ? diagnosis::HopCaseNames()
                                                              : std::vector<std::string>{which};
    auto base_of = [&](bool robot) {
      if (!base_path.empty()) return diagnosis::LoadModelFile(base_path);
      const std::string file = robot ? "config/robot_rom.yaml" : "config/plate_rom.yaml";
      return diagnosis::LoadModelFile(tools::PackageRoot(file) + "/" + file);
    };
    for (const std::string& name : names) {
      diagnosis::ConcealedCase c = diagnosis::MakeConcealedCase(name, base_of(diagnosis::IsHopCase(name)));
      c.realism = realism;
      const std::string dir = out_dir + "/" + name;
      diagnosis::WriteCaseFiles(dir, c);
      // A real rig's bag says nothing of the truth: no config topic.
      std::size_t n = 0;
      if (c.truth.IsRobot()) {
        for (const auto& r : diagnosis::RecordHopCase(c))
          granular_hopper_ros::WriteHopRecording(dir + "/hop_" + std::to_string(n++) + ".bag", r);
      } else {
        for (const auto& r : diagnosis::RecordCase(c))
          granular_hopper_ros::WritePlateRecording(dir + "/trial_" + std::to_string(n++) + ".bag", r);
      }
      std::printf("%s: %zu %s bag(s), model.yaml, truth.yaml in %s (expected verdict %s)\n", name.c_str(), n,
                  c.truth.IsRobot() ? "hop" : "trial", dir.c_str(), c.expected_verdict.c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hop_conceal: %s\n", e.what());
    return 1;
  }
  return 0;
}
