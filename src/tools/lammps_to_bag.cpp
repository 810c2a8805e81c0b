// lammps_to_bag: LAMMPS plate-intrusion CSVs (the DEM anchors) as recording bags that hop_diagnose reads.
//   rosrun granular_hopper lammps_to_bag [--angle-deg D] [--no-terrain] --out OUT.bag IN.csv
//   rosrun granular_hopper lammps_to_bag [--angle-deg D] [--no-terrain] --out-dir DIR IN.csv...
// With --out-dir each IN.csv becomes DIR/trial_<stem>.bag. The angle is read from each file name (_th60 -> 60 deg)
// unless --angle-deg gives it. Stamps are the CSV's t + 1 s. Every input is read and checked before any bag is written.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/kickoff_profile.h"
#include "granular_hopper/diagnosis/lammps_csv.h"
#include "granular_hopper/diagnosis/recording.h"
#include "granular_hopper/ros/recording_bag.h"
#include "tool_args.h"

namespace {

using namespace granular_hopper;
namespace fs = std::filesystem;

constexpr double kStartTime_s = 1.0;  // bag stamp of the CSV's t = 0

int Usage(const char* why) {
  if (why) std::fprintf(stderr, "lammps_to_bag: %s\n", why);
  std::fprintf(stderr,
               "usage: lammps_to_bag [--angle-deg D] [--no-terrain] --out OUT.bag IN.csv\n"
               "       lammps_to_bag [--angle-deg D] [--no-terrain] --out-dir DIR IN.csv...\n"
               "  --angle-deg D  drive angle below the horizontal, (0, 90] deg (default: from the file name, _th60)\n"
               "  --no-terrain   leave out /plate/terrain_wrench (Fc_x/y/z)\n"
               "  --out-dir DIR  one bag per input, DIR/trial_<stem>.bag\n");
  return 1;
}

// A bag that fails half-way (a full disk) would still be closed under its name by the writer's destructor; write
// it under a temporary name and move it only once it is complete.
void WriteWhole(const std::string& bag, const diagnosis::PlateRecording& r) {
  const std::string partial = bag + ".partial";
  try {
    granular_hopper_ros::WritePlateRecording(partial, r);
    fs::rename(partial, bag);
  } catch (...) {
    std::error_code ignored;
    fs::remove(partial, ignored);
    fs::remove(partial + ".active", ignored);
    throw;
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::optional<double> angle_deg;
  bool with_terrain = true;
  std::string out_bag, out_dir;
  std::vector<std::string> inputs;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (tools::IsRosRemapArg(a)) continue;
      auto value = [&] { return tools::NextArg(argc, argv, i); };
      if (a == "--angle-deg")
        angle_deg = tools::ParseNumber(a, value());
      else if (a == "--no-terrain")
        with_terrain = false;
      else if (a == "--out")
        out_bag = value();
      else if (a == "--out-dir")
        out_dir = value();
      else if (a == "-h" || a == "--help") {
        Usage(nullptr);
        return 0;
      } else if (a.rfind("--", 0) == 0)
        return Usage(("unknown argument '" + a + "'").c_str());
      else
        inputs.push_back(a);
    }
    if (inputs.empty()) return Usage("no input CSV");
    if (out_bag.empty() == out_dir.empty()) return Usage("give exactly one of --out and --out-dir");
    if (!out_bag.empty() && inputs.size() != 1) {
      return Usage(("--out takes one input, got " + std::to_string(inputs.size()) + "; use --out-dir").c_str());
    }

    // Read and check everything first, so that a bad input leaves no bags at all.
    std::vector<diagnosis::PlateRecording> recordings;
    std::vector<std::string> bags;
    std::set<std::string> seen;
    for (const std::string& in : inputs) {
      recordings.push_back(diagnosis::ReadLammpsIntrusionCsv(in, angle_deg, with_terrain));
      // The deck's clock starts at 0, which a bag cannot hold as a record time (and ROS reads a zero stamp as
      // unset); start at 1 s as dem_sweep's bags do. Alignment removes the offset again.
      for (diagnosis::Stream* st : {&recordings.back().command_N, &recordings.back().position_m,
                                    recordings.back().terrain_N ? &*recordings.back().terrain_N : nullptr}) {
        if (st) {
          for (double& t : st->t_s) t += kStartTime_s;
        }
      }
      // What hop_diagnose does first (at its default 1 ms grid): a bag it cannot align is not worth writing.
      diagnosis::Align(recordings.back(), 1e-3);
      const std::string bag = out_bag.empty() ? out_dir + "/trial_" + fs::path(in).stem().string() + ".bag" : out_bag;
      if (fs::is_directory(bag)) throw core::InvalidArgument("cannot write bag '" + bag + "': it is a directory");
      if (!seen.insert(fs::path(bag).lexically_normal().string()).second) {
        throw core::InvalidArgument("'" + in + "' would be written to " + bag + " as well as an earlier input");
      }
      bags.push_back(bag);
    }
    if (!out_dir.empty()) fs::create_directories(out_dir);
    for (std::size_t k = 0; k < recordings.size(); ++k) {
      const diagnosis::PlateRecording& r = recordings[k];
      WriteWhole(bags[k], r);
      const Eigen::Vector3d& f_peak =
          *std::max_element(r.command_N.v.begin(), r.command_N.v.end(),
                            [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return a.norm() < b.norm(); });
      const Eigen::Vector3d& p_end = r.position_m.v.back();
      std::printf("%s -> %s: %zu samples, stamps %.4g..%.4g s, drive %.4g N at %.4g deg, end dx %.4g m z %.4g m%s\n",
                  r.source.c_str(), bags[k].c_str(), r.command_N.size(), r.command_N.t_s.front(),
                  r.command_N.t_s.back(), f_peak.norm(), core::RadToDeg(std::atan2(-f_peak.z(), f_peak.x())), p_end.x(),
                  p_end.z(), r.terrain_N ? ", with terrain" : "");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lammps_to_bag: %s\n", e.what());
    return 1;
  }
  return 0;
}
