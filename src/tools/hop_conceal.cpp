// hop_conceal: "real" recordings from a truth model with one effect more than the model the diagnosis is given,
// the effect concealed, and the ground truth in a sidecar the diagnosis never reads.
//   rosrun granular_hopper hop_conceal --case NAME|all --out DIR [--base CONFIG.yaml]
// Writes DIR/<case>/trial_<k>.bag, DIR/<case>/model.yaml (what to diagnose against) and DIR/<case>/truth.yaml.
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
  std::string names;
  for (const auto& n : diagnosis::ConcealedCaseNames()) names += " " + n;
  std::fprintf(stderr, "usage: hop_conceal --case NAME|all --out DIR [--base CONFIG.yaml]\n  cases:%s\n",
               names.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string which, out_dir, base_path;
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
      else if (a == "-h" || a == "--help") {
        Usage(nullptr);
        return 0;
      } else
        return Usage(("unknown argument '" + a + "'").c_str());
    }
    if (which.empty()) return Usage("--case is required");
    if (out_dir.empty()) return Usage("--out is required");
    if (base_path.empty()) base_path = tools::PackageRoot("config/plate_rom.yaml") + "/config/plate_rom.yaml";
    const PlateScenario base = LoadPlateScenarioFile(base_path);
    const std::vector<std::string> names =
        which == "all" ? diagnosis::ConcealedCaseNames() : std::vector<std::string>{which};
    for (const std::string& name : names) {
      const diagnosis::ConcealedCase c = diagnosis::MakeConcealedCase(name, base);
      const std::string dir = out_dir + "/" + name;
      diagnosis::WriteCaseFiles(dir, c);
      const auto recordings = diagnosis::RecordCase(c);
      for (std::size_t k = 0; k < recordings.size(); ++k) {
        // A real rig's bag says nothing of the truth: no config topic.
        granular_hopper_ros::WritePlateRecording(dir + "/trial_" + std::to_string(k) + ".bag", recordings[k]);
      }
      std::printf("%s: %zu trial bag(s), model.yaml, truth.yaml in %s (expected verdict %s)\n", name.c_str(),
                  recordings.size(), dir.c_str(), c.expected_verdict.c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hop_conceal: %s\n", e.what());
    return 1;
  }
  return 0;
}
