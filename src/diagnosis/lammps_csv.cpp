#include "granular_hopper/diagnosis/lammps_csv.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <regex>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/kickoff_profile.h"

namespace granular_hopper::diagnosis {

using core::FormatNumber;
using core::FormatShort;
using core::InvalidArgument;

namespace {

// DriveOnset's default: the first row must be at or below this share of the peak, so that there is a sample before
// the onset to align on.
constexpr double kOnsetFraction = 1e-3;

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> SplitCells(const std::string& line) {
  std::vector<std::string> cells;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    cells.push_back(Trim(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) return cells;
    start = comma + 1;
  }
}

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::string At(const std::string& source, std::size_t line) { return "'" + source + "' line " + std::to_string(line); }

double ParseCell(const std::string& cell, const std::string& source, std::size_t line, const std::string& column) {
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  if (cell.empty() || *end != '\0') {
    throw InvalidArgument(At(source, line) + ", column " + column + ": '" + cell + "' is not a number");
  }
  if (!std::isfinite(v)) {
    throw InvalidArgument(At(source, line) + ", column " + column + ": '" + cell + "' is not finite");
  }
  return v;
}

}  // namespace

std::vector<std::string> LammpsIntrusionColumns(bool with_terrain) {
  std::vector<std::string> c{"t", "F_drive", "dx_plate", "depth_z"};
  if (with_terrain) c.insert(c.end(), {"Fc_x", "Fc_y", "Fc_z"});
  return c;
}

std::optional<double> LammpsAngleFromName(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  static const std::regex kTheta("_th([0-9]+(\\.[0-9]+)?)(?![0-9])");
  std::optional<double> angle;
  for (auto it = std::sregex_iterator(name.begin(), name.end(), kTheta); it != std::sregex_iterator(); ++it) {
    angle = std::strtod((*it)[1].str().c_str(), nullptr);
  }
  return angle;
}

PlateRecording ParseLammpsIntrusionCsv(std::istream& in, const std::string& source, std::optional<double> angle_deg,
                                       bool with_terrain) {
  const bool from_name = !angle_deg;
  if (from_name) angle_deg = LammpsAngleFromName(source);
  if (!angle_deg) {
    throw InvalidArgument("'" + source +
                          "': no drive angle: the file name has no _th<deg> (as in intrude_n40k_th60.csv) and none "
                          "was given");
  }
  const std::string angle_origin = from_name ? " (from the file name)" : " (given)";
  if (!core::Interval::OpenClosed(0.0, 90.0).Contains(*angle_deg)) {
    throw InvalidArgument("'" + source + "': drive angle = " + FormatNumber(*angle_deg) + " deg" + angle_origin +
                          " is out of range: expected (0, 90] deg below the horizontal");
  }
  // Exactly vertical at 90 deg: cos(pi/2) is 6e-17 in doubles, which would tilt the command by a hair.
  const double theta_rad = core::DegToRad(*angle_deg);
  const Eigen::Vector3d axis_W(*angle_deg == 90.0 ? 0.0 : std::cos(theta_rad), 0.0, -std::sin(theta_rad));

  std::string line;
  std::size_t line_no = 0;
  std::vector<std::string> header;
  while (header.empty() && std::getline(in, line)) {
    ++line_no;
    if (!Trim(line).empty()) header = SplitCells(line);
  }
  if (header.empty()) throw InvalidArgument("'" + source + "' is empty: expected a header line naming the columns");
  const std::size_t header_line = line_no;
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (!index.emplace(header[i], i).second) {
      throw InvalidArgument(At(source, header_line) + ": column '" + header[i] + "' appears twice in the header");
    }
  }
  const std::vector<std::string> needed = LammpsIntrusionColumns(with_terrain);
  std::vector<std::string> missing;
  for (const auto& c : needed) {
    if (!index.count(c)) missing.push_back(c);
  }
  if (!missing.empty()) {
    throw InvalidArgument(At(source, header_line) + ": missing column(s) " + Join(missing) + " (needed: " +
                          Join(needed) + (with_terrain ? "; the Fc_* ones can be left out without terrain" : "") + ")");
  }
  const std::size_t c_t = index["t"], c_f = index["F_drive"], c_dx = index["dx_plate"], c_depth = index["depth_z"];
  const std::size_t c_fx = with_terrain ? index["Fc_x"] : 0, c_fy = with_terrain ? index["Fc_y"] : 0,
                    c_fz = with_terrain ? index["Fc_z"] : 0;

  PlateRecording r;
  r.source = source;
  r.command_N.topic = "/plate/command";
  r.position_m.topic = "/plate/pose";
  if (with_terrain) r.terrain_N = Stream{"/plate/terrain_wrench", {}, {}};
  std::vector<double> drive_N;
  std::vector<std::size_t> row_line;
  while (std::getline(in, line)) {
    ++line_no;
    if (Trim(line).empty()) continue;
    const std::vector<std::string> cells = SplitCells(line);
    if (cells.size() != header.size()) {
      throw InvalidArgument(At(source, line_no) + ": " + std::to_string(cells.size()) + " cells, but the header has " +
                            std::to_string(header.size()) + " columns");
    }
    auto cell = [&](std::size_t c) { return ParseCell(cells[c], source, line_no, header[c]); };
    const double t_s = cell(c_t);
    if (!r.command_N.t_s.empty() && !(t_s > r.command_N.t_s.back())) {
      throw InvalidArgument(At(source, line_no) + ", column t: t = " + FormatNumber(t_s) +
                            " s does not increase (previous row: " + FormatNumber(r.command_N.t_s.back()) + " s)");
    }
    const double f_N = cell(c_f);
    if (f_N < 0.0) {
      throw InvalidArgument(At(source, line_no) + ", column F_drive: " + FormatNumber(f_N) +
                            " N is out of range: expected [0, inf) N, the drive's magnitude along its axis");
    }
    // Displacement of the bottom-face centre Po from its start, in the world frame W (z up).
    const Eigen::Vector3d p_WPo(cell(c_dx), 0.0, -cell(c_depth));
    r.command_N.t_s.push_back(t_s);
    r.command_N.v.push_back(f_N * axis_W);
    r.position_m.t_s.push_back(t_s);
    r.position_m.v.push_back(p_WPo);
    if (r.terrain_N) {
      r.terrain_N->t_s.push_back(t_s);
      r.terrain_N->v.emplace_back(cell(c_fx), cell(c_fy), cell(c_fz));
    }
    drive_N.push_back(f_N);
    row_line.push_back(line_no);
  }
  if (drive_N.size() < 2) {
    throw InvalidArgument("'" + source + "' has " + std::to_string(drive_N.size()) +
                          " data row(s); at least 2 are needed (one before the drive's onset)");
  }

  const double peak_N = *std::max_element(drive_N.begin(), drive_N.end());
  if (!(peak_N > 0.0)) {
    throw InvalidArgument("'" + source +
                          "', column F_drive: the drive is 0 N in every row; there is no onset to align on");
  }
  if (drive_N.front() > kOnsetFraction * peak_N) {
    throw InvalidArgument(At(source, row_line.front()) + ", column F_drive: " + FormatNumber(drive_N.front()) +
                          " N at the first row (t = " + FormatNumber(r.command_N.t_s.front()) +
                          " s): expected at most " + FormatShort(kOnsetFraction * peak_N) + " N (" +
                          FormatNumber(kOnsetFraction) + " of the peak " + FormatShort(peak_N) +
                          " N); the recording must start before the drive's onset");
  }

  for (std::size_t i = 0; i < r.position_m.size(); ++i) {
    const Eigen::Vector3d& p_WPo = r.position_m.v[i];
    if (p_WPo.norm() <= kLammpsAxisCheckMin_m) continue;
    // Angle to the axis line, not the ray: a plate pushed back behind its start still moves on the axis.
    const double off_deg = core::RadToDeg(std::atan2(p_WPo.cross(axis_W).norm(), std::abs(p_WPo.dot(axis_W))));
    if (off_deg > kLammpsAxisToleranceDeg) {
      const Eigen::Vector3d forward = p_WPo.dot(axis_W) >= 0.0 ? p_WPo : Eigen::Vector3d(-p_WPo);
      throw InvalidArgument(At(source, row_line[i]) + " (t = " + FormatNumber(r.position_m.t_s[i]) +
                            " s): the plate moved along " +
                            FormatShort(core::RadToDeg(std::atan2(-forward.z(), forward.x()))) +
                            " deg below the horizontal (dx_plate " + FormatShort(p_WPo.x()) + " m, depth_z " +
                            FormatShort(-p_WPo.z()) + " m), but the drive angle is " + FormatNumber(*angle_deg) +
                            " deg" + angle_origin + "; the deck keeps the plate on its axis, so expected within " +
                            FormatNumber(kLammpsAxisToleranceDeg) + " deg of it");
    }
  }
  return r;
}

PlateRecording ReadLammpsIntrusionCsv(const std::string& path, std::optional<double> angle_deg, bool with_terrain) {
  std::ifstream in(path);
  if (!in) throw InvalidArgument("cannot open LAMMPS CSV '" + path + "': " + std::strerror(errno));
  return ParseLammpsIntrusionCsv(in, path, angle_deg, with_terrain);
}

}  // namespace granular_hopper::diagnosis
