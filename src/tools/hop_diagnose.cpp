// hop_diagnose: where a simulation and real recordings differ, which physics the model left out, and the fit with
// it added.
//   rosrun granular_hopper hop_diagnose --model CONFIG.yaml --out DIR [options] REAL.bag...
// Writes DIR/diagnosis.json, DIR/report.md, DIR/series_<k>.csv and, unless --no-plots, the report's PNGs.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/process.h"
#include "granular_hopper/diagnosis/diagnose.h"
#include "granular_hopper/diagnosis/report.h"
#include "granular_hopper/ros/launch_end.h"
#include "granular_hopper/ros/recording_bag.h"
#include "tool_args.h"

namespace {

using namespace granular_hopper;

int Usage(const char* why) {
  if (why) std::fprintf(stderr, "hop_diagnose: %s\n", why);
  std::fprintf(stderr,
               "usage: hop_diagnose --model CONFIG.yaml --out DIR [options] REAL.bag...\n"
               "  --model CONFIG.yaml  the ROM configuration the simulation used, plate or robot (default: the config\n"
               "                       the first bag carries on /granular_hopper/config, as the simulator's bags do)\n"
               "  REAL.bag             plate trials (/plate/command, /plate/pose) or robot hops (/kickoff and\n"
               "                       /hopper/body_pose or /hopper/imu; one hop per kick-off), all of one kind\n"
               "  --fit a,b,...        existing parameters to recalibrate (default: every one the model enables)\n"
               "  --dt S               alignment grid step [s] (default 0.001)\n"
               "  --flight S|all       hops: the flight kept after take-off [s] (default 0.1; all: up to touch-down)\n"
               "  --bootstrap N        resamples of the trials for the 95 %% intervals (default 20; 0: none)\n"
               "  --max-terms N        terms added one after another at most (default 2)\n"
               "  --seed N             of the bootstrap (default 1)\n"
               "  --no-discover        only the ROM's own laws as candidate terms (no search of the residual)\n"
               "  --no-measurement     no pose delay or channel gain as an explanation\n"
               "  --no-plots           tables and report only\n"
               "  --quiet              no progress lines\n"
               "exit status: 0 diagnosed, 1 bad arguments or input (the message names it), 2 failed while running\n");
  return 1;
}

std::vector<std::string> SplitComma(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t comma = s.find(',', start);
    const std::string item = s.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (!item.empty()) out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace

int Run(int argc, char** argv) {
  std::string model_path, out_dir;
  std::vector<std::string> bags;
  double dt_s = 1e-3, flight_s = diagnosis::kDefaultFlightS;
  bool plots = true, quiet = false;
  diagnosis::DiagnosisOptions options;
  std::vector<diagnosis::AlignedTrial> trials;
  diagnosis::Model model;
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (tools::IsRosRemapArg(a)) continue;
      auto value = [&] { return tools::NextArg(argc, argv, i); };
      if (a == "--model") {
        model_path = value();
      } else if (a == "--out") {
        out_dir = value();
      } else if (a == "--fit") {
        options.existing = SplitComma(value());
      } else if (a == "--dt") {
        dt_s = tools::ParseNumber(a, value());
      } else if (a == "--flight") {
        const std::string v = value();
        flight_s = v == "all" ? HUGE_VAL : tools::ParseNumber(a, v);
        if (!(flight_s > 0.0)) return Usage("--flight: expected a positive time [s] or all");
      } else if (a == "--bootstrap") {
        options.bootstrap = static_cast<int>(tools::ParseNumber(a, value()));
      } else if (a == "--max-terms") {
        const double n = tools::ParseNumber(a, value());
        core::RequireIn("--max-terms", n, core::Interval::Closed(1.0, 6.0));
        options.max_terms = static_cast<std::size_t>(n);
      } else if (a == "--seed") {
        options.seed = static_cast<unsigned>(tools::ParseNumber(a, value()));
      } else if (a == "--no-discover") {
        options.discover = false;
      } else if (a == "--no-measurement") {
        options.measurement = false;
      } else if (a == "--no-plots") {
        plots = false;
      } else if (a == "--quiet") {
        quiet = true;
      } else if (a == "-h" || a == "--help") {
        Usage(nullptr);
        return 0;
      } else if (!a.empty() && a[0] == '-') {
        return Usage(("unknown option '" + a + "'").c_str());
      } else {
        bags.push_back(a);
      }
    }
    if (out_dir.empty()) return Usage("--out is required");
    if (bags.empty()) return Usage("no recording bags given");
    diagnosis::CheckOutputDirectory(out_dir);  // before minutes of analysis, not after
    core::RequireIn("--dt", dt_s, core::Interval::OpenClosed(0.0, 0.1), "s");
    options.Validate();

    // Plate trials (one per bag) or robot hops (one per kick-off in each bag), by what the bags record.
    // Hops are aligned once the model is known: it names the leg's joint a /joint_states is read for.
    granular_hopper_ros::RecordingBags read = granular_hopper_ros::ReadRecordingBags(bags, dt_s);
    trials = std::move(read.plate_trials);
    const std::string& config_yaml = read.config_yaml;
    if (model_path.empty()) {
      if (config_yaml.empty())
        throw core::InvalidArgument("no --model given, and '" + bags.front() +
                                    "' carries no /granular_hopper/config to take the model from");
      // A recorded robot config names its URDF by absolute path; a relative one is the package's.
      model = diagnosis::LoadModel(YAML::Load(config_yaml), "'" + bags.front() + "' config",
                                   tools::PackageRoot("config/robot_rom.yaml") + "/config");
      model_path = bags.front() + " (/granular_hopper/config)";
    } else {
      model = diagnosis::LoadModelFile(model_path);
    }
    if (model.backend() != "rom") {
      throw core::InvalidArgument("model '" + model_path + "' has backend: " + model.backend() +
                                  "; the diagnosis fits the reduced-order model, expected backend: rom");
    }
    const std::string joint =
        model.IsRobot() ? model.robot_params().model.names.joints[0] : diagnosis::kDefaultLegJoint;
    for (const diagnosis::HopRecording& r : read.hops) {
      for (auto& t : diagnosis::AlignHops(r, dt_s, 10, flight_s, joint)) trials.push_back(std::move(t));
    }
    if (trials.front().hop.has_value() != model.IsRobot()) {
      throw core::InvalidArgument(
          "the recordings are " + std::string(trials.front().hop ? "robot hops" : "plate trials") + " but model '" +
          model_path + "' is a " + model.kind() + " scenario: give a " +
          (trials.front().hop ? "robot config (config/robot_rom.yaml)" : "plate config (config/plate_rom.yaml)"));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hop_diagnose: %s\n", e.what());
    return 1;
  }
  try {
    if (!quiet) {
      std::fprintf(stderr, "hop_diagnose: %zu %s against %s\n", trials.size(), model.IsRobot() ? "hop(s)" : "trial(s)",
                   model_path.c_str());
    }
    const auto progress = [&](const std::string& line) {
      if (!quiet) std::fprintf(stderr, "[%6.1f s] %s\n", elapsed(), line.c_str());
    };
    const diagnosis::Dataset data = diagnosis::MakeDataset(trials);
    const diagnosis::Diagnosis d = diagnosis::Diagnose(data, model, options, progress);
    diagnosis::WriteDiagnosis(out_dir, d, data);
    if (plots) {
      const std::string root = tools::PackageRoot("scripts/plot_diagnosis.py");
      if (core::RunProgram({"/usr/bin/python3", root + "/scripts/plot_diagnosis.py", out_dir}) != 0)
        std::fprintf(stderr, "hop_diagnose: plotting failed (diagnosis.json and report.md are written)\n");
    }
    std::printf("verdict: %s\n", d.verdict.c_str());
    for (const auto& t : d.missing_physics) {
      std::printf("missing physics: %s%s (delta BIC %.1f)", t.term.c_str(),
                  t.formula.empty() ? "" : (", discovered: " + t.formula).c_str(), t.delta_bic);
      for (const auto& [k, v] : t.parameters) std::printf("  %s = %s", k.c_str(), core::FormatShort(v).c_str());
      std::printf("\n");
    }
    for (const auto& m : d.measurement)
      std::printf("measurement fault: %s%s = %s%s (delta BIC %.1f)\n", m.kind.c_str(),
                  m.channel.empty() ? "" : (" of " + m.channel).c_str(), core::FormatShort(m.estimate).c_str(),
                  m.kind == "pose_delay" ? " s" : "", m.delta_bic);
    for (const auto& u : d.unexplained)
      std::printf("unexplained: %s in %s, %.3f-%.3f s, %zu trial(s), %.2f noise units\n", u.channel.c_str(),
                  diagnosis::PhaseName(u.phase), u.t_start_s, u.t_end_s, u.trials.size(), u.size);
    for (const auto& x : d.suspect)
      std::printf("suspect: %s = %s, %s\n", x.parameter.c_str(), core::FormatShort(x.value).c_str(), x.reason.c_str());
    if (!d.confounded_with.empty()) {
      std::printf("cannot tell apart:");
      for (const auto& t : d.confounded_with) std::printf(" %s", t.c_str());
      std::printf("\n");
    }
    std::printf("mismatch: %s in %s, %.3f-%.3f s\n", d.mismatch.channel.c_str(), diagnosis::PhaseName(d.mismatch.phase),
                d.mismatch.t_start_s, d.mismatch.t_end_s);
    std::printf("held-out NRMSE: baseline %.4g, recalibrated %.4g, augmented %.4g\n", d.baseline.heldout_nrmse,
                d.recalibrated_fit.heldout_nrmse, d.augmented.heldout_nrmse);
    std::printf("wrote %s/diagnosis.json, report.md, recalibrated.yaml and augmented.yaml in %.1f s\n", out_dir.c_str(),
                elapsed());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hop_diagnose: %s\n", e.what());
    return 2;
  }
  return 0;
}

int main(int argc, char** argv) {
  const int code = Run(argc, argv);
  // From a launch file: end the launch as Ctrl-C would, not by a required node's death (roslaunch's red alarm).
  if (code == 0 && granular_hopper_ros::StartedByLaunch(argc, argv)) granular_hopper_ros::EndParentLaunch(nullptr);
  return code;
}
