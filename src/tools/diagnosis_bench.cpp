// diagnosis_bench: wall time of a 10-trial diagnosis with the discovery and the fault search on (the target: under 30 s
// on 2 cores).
//   rosrun granular_hopper diagnosis_bench [--case NAME] [--trials N] [--bootstrap N]
// The case's truth recorded at 90/75/60/45/30 deg, each at 500 and 350 N, then the whole diagnosis. Last line:
// diagnosis_<N>_trials_s=<seconds>.
#include <chrono>
#include <cstdio>
#include <string>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/diagnosis/concealed.h"
#include "granular_hopper/diagnosis/diagnose.h"
#include "tool_args.h"

int main(int argc, char** argv) {
  using namespace granular_hopper;
  std::string name = "angle_dependent_friction";
  int n_trials = 10;
  diagnosis::DiagnosisOptions options;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (tools::IsRosRemapArg(a)) continue;
      if (i + 1 >= argc) throw core::InvalidArgument(a + " needs a value");
      const std::string v = argv[++i];
      if (a == "--case")
        name = v;
      else if (a == "--trials")
        n_trials = static_cast<int>(tools::ParseNumber(a, v));
      else if (a == "--bootstrap")
        options.bootstrap = static_cast<int>(tools::ParseNumber(a, v));
      else
        throw core::InvalidArgument("unknown argument '" + a + "' (expected --case, --trials, --bootstrap)");
    }
    core::RequireIn("--trials", n_trials, core::Interval::Closed(1.0, 100.0));
    const std::string root = tools::PackageRoot("config/plate_rom.yaml");
    diagnosis::ConcealedCase c =
        diagnosis::MakeConcealedCase(name, LoadPlateScenarioFile(root + "/config/plate_rom.yaml"));
    c.trials.clear();
    const double angles[] = {90.0, 75.0, 60.0, 45.0, 30.0};
    for (int k = 0; k < n_trials; ++k) c.trials.push_back({angles[(k / 2) % 5], k % 2 ? 350.0 : 500.0, 0.1});
    std::vector<diagnosis::AlignedTrial> trials;
    for (const auto& r : diagnosis::RecordCase(c)) trials.push_back(diagnosis::Align(r, 1e-3));
    const auto t0 = std::chrono::steady_clock::now();
    const auto progress = [&](const std::string& line) {
      std::fprintf(stderr, "[%6.1f s] %s\n",
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), line.c_str());
    };
    const diagnosis::Diagnosis d = diagnosis::Diagnose(trials, c.model, options, progress);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("case %s, %d trials: verdict %s", name.c_str(), n_trials, d.verdict.c_str());
    for (const auto& t : d.missing_physics) std::printf(", %s", t.term.c_str());
    std::printf("; %d simulations of the trial set, bootstrap %d\n", d.simulations, options.bootstrap);
    std::printf("diagnosis_%d_trials_s=%.2f\n", n_trials, s);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "diagnosis_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
