// LAMMPS intrusion CSVs as plate recordings: the vectors and their signs, every rejected input named, the anchors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>

#include "../test_util.h"
#include "granular_hopper/diagnosis/compare.h"
#include "granular_hopper/diagnosis/lammps_csv.h"

namespace granular_hopper::diagnosis {
namespace {

using gh_test::ErrorOf;

// Round-trip precision, so that the parsed values are the ones the test computed.
std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

const char* const kHeader =
    "t,F_drive,s_axis,v_axis,dx_plate,depth_z,vx_plate,vz_plate,Fc_x,Fc_y,Fc_z,N_bottom,F_fric_bottom,Ft_bottom,"
    "mu_bottom,N_bottom_in,Ft_bottom_in,mu_bottom_in,KE_bed,vmax_bed";

// The deck's table, as cells: 20 rows every 0.5 ms, the drive rising 10 N per row from 0, the plate moving
// s = 1e-4 i^2 m along the axis at `angle_deg`, the bed pushing back and up.
std::vector<std::vector<std::string>> Table(double angle_deg, int rows = 20) {
  std::vector<std::vector<std::string>> table;
  std::vector<std::string> header;
  std::stringstream h(kHeader);
  for (std::string c; std::getline(h, c, ',');) header.push_back(c);
  table.push_back(header);
  const double a = angle_deg * M_PI / 180.0;
  const double cos_a = angle_deg == 90.0 ? 0.0 : std::cos(a);  // the deck writes dx_plate 0 at 90 deg
  for (int i = 0; i < rows; ++i) {
    const double s = 1e-4 * i * i;
    std::vector<std::string> row(header.size(), "0");
    row[0] = Num(5e-4 * i);
    row[1] = Num(10.0 * i);
    row[2] = Num(s);
    row[4] = Num(s * cos_a);
    row[5] = Num(s * std::sin(a));
    row[8] = Num(-1.0 * i);
    row[9] = Num(0.25);
    row[10] = Num(4.0 * i);
    table.push_back(row);
  }
  return table;
}

std::string Text(const std::vector<std::vector<std::string>>& table) {
  std::string out;
  for (const auto& row : table) {
    for (std::size_t c = 0; c < row.size(); ++c) out += (c ? "," : "") + row[c];
    out += "\n";
  }
  return out;
}

PlateRecording Parse(const std::string& text, const std::string& source = "run_th60.csv",
                     std::optional<double> angle_deg = std::nullopt, bool with_terrain = true) {
  std::istringstream in(text);
  return ParseLammpsIntrusionCsv(in, source, angle_deg, with_terrain);
}

std::string ParseError(const std::string& text, const std::string& source = "run_th60.csv",
                       std::optional<double> angle_deg = std::nullopt, bool with_terrain = true) {
  return ErrorOf([&] { Parse(text, source, angle_deg, with_terrain); });
}

// Drops a column from the header and every row.
std::vector<std::vector<std::string>> Without(std::vector<std::vector<std::string>> table, const std::string& name) {
  const auto c = std::find(table[0].begin(), table[0].end(), name) - table[0].begin();
  for (auto& row : table) row.erase(row.begin() + c);
  return table;
}

TEST(LammpsCsv, AngleComesFromTheFileName) {
  EXPECT_EQ(LammpsAngleFromName("intrude_n40k_th60_centered.csv"), 60.0);
  EXPECT_EQ(LammpsAngleFromName("../shared/anchors/lammps/out/intrude_n40k_th90.csv"), 90.0);
  EXPECT_EQ(LammpsAngleFromName("run_th7.5.csv"), 7.5);
  EXPECT_EQ(LammpsAngleFromName("a_th30_th45.csv"), 45.0);  // the last one
  EXPECT_FALSE(LammpsAngleFromName("intrude_n40k.csv").has_value());
  EXPECT_FALSE(LammpsAngleFromName("run_thick.csv").has_value());
  EXPECT_FALSE(LammpsAngleFromName("/data/set_th60/run.csv").has_value());  // the directory does not count
}

TEST(LammpsCsv, CommandPoseAndTerrainFollowTheDeckConventions) {
  const PlateRecording r = Parse(Text(Table(60.0)));
  EXPECT_EQ(r.source, "run_th60.csv");
  EXPECT_EQ(r.command_N.topic, "/plate/command");
  EXPECT_EQ(r.position_m.topic, "/plate/pose");
  ASSERT_TRUE(r.terrain_N.has_value());
  EXPECT_EQ(r.terrain_N->topic, "/plate/terrain_wrench");
  EXPECT_TRUE(r.config_yaml.empty());
  ASSERT_EQ(r.command_N.size(), 20u);
  ASSERT_EQ(r.position_m.size(), 20u);
  ASSERT_EQ(r.terrain_N->size(), 20u);
  const double c = std::cos(M_PI / 3.0), s = std::sin(M_PI / 3.0);
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_NEAR(r.command_N.t_s[i], 5e-4 * i, 1e-12);
    EXPECT_EQ(r.position_m.t_s[i], r.command_N.t_s[i]);
    EXPECT_EQ(r.terrain_N->t_s[i], r.command_N.t_s[i]);
  }
  // Row 10: 100 N down and forward at 60 deg; the plate 1 cm along the axis, below its start (z < 0), forward.
  EXPECT_NEAR(r.command_N.v[10].x(), 100.0 * c, 1e-9);
  EXPECT_EQ(r.command_N.v[10].y(), 0.0);
  EXPECT_NEAR(r.command_N.v[10].z(), -100.0 * s, 1e-9);
  EXPECT_NEAR(r.position_m.v[10].x(), 0.01 * c, 1e-8);
  EXPECT_EQ(r.position_m.v[10].y(), 0.0);
  EXPECT_NEAR(r.position_m.v[10].z(), -0.01 * s, 1e-8);
  EXPECT_EQ(r.terrain_N->v[10], Eigen::Vector3d(-10.0, 0.25, 40.0));
  EXPECT_EQ(r.command_N.v[0], Eigen::Vector3d::Zero());

  const AlignedTrial a = Align(r, 5e-4);
  EXPECT_EQ(a.clock_offset_s, 0.0);  // the first row, just before the drive rises
  EXPECT_EQ(a.t_s.size(), 20u);
  EXPECT_NEAR(DriveAngle(a) * 180.0 / M_PI, 60.0, 1e-9);

  const PlateRecording bare = Parse(Text(Table(60.0)), "run_th60.csv", std::nullopt, false);
  EXPECT_FALSE(bare.terrain_N.has_value());
  EXPECT_EQ(bare.command_N.v[10], r.command_N.v[10]);
}

TEST(LammpsCsv, AVerticalDriveHasNoHorizontalPart) {
  const PlateRecording r = Parse(Text(Table(90.0)), "run_th90.csv");
  EXPECT_EQ(r.command_N.v[10], Eigen::Vector3d(0.0, 0.0, -100.0));
  EXPECT_EQ(r.position_m.v[10].x(), 0.0);
  EXPECT_NEAR(r.position_m.v[10].z(), -0.01, 1e-12);
}

TEST(LammpsCsv, TheGivenAngleOverridesTheName) {
  const PlateRecording r = Parse(Text(Table(45.0)), "run_th60.csv", 45.0);
  EXPECT_NEAR(r.command_N.v[10].x(), -r.command_N.v[10].z(), 1e-9);
  EXPECT_NEAR(r.command_N.v[10].norm(), 100.0, 1e-9);
}

TEST(LammpsCsv, MissingAndDuplicateColumnsAreNamed) {
  std::string e = ParseError(Text(Without(Without(Table(60.0), "depth_z"), "Fc_y")));
  EXPECT_NE(e.find("'run_th60.csv' line 1: missing column(s) depth_z, Fc_y (needed: t, F_drive, dx_plate, depth_z, "
                   "Fc_x, Fc_y, Fc_z"),
            std::string::npos)
      << e;
  // Without terrain the contact force is not needed.
  const PlateRecording r = Parse(Text(Without(Table(60.0), "Fc_y")), "run_th60.csv", std::nullopt, false);
  EXPECT_EQ(r.command_N.size(), 20u);
  e = ParseError(Text(Without(Table(60.0), "Fc_y")), "run_th60.csv", std::nullopt, false);
  EXPECT_EQ(e, "");
  auto table = Table(60.0);
  table[0][3] = "t";
  e = ParseError(Text(table));
  EXPECT_NE(e.find("'run_th60.csv' line 1: column 't' appears twice in the header"), std::string::npos) << e;
  e = ParseError("");
  EXPECT_NE(e.find("'run_th60.csv' is empty: expected a header line"), std::string::npos) << e;
}

TEST(LammpsCsv, BadCellsAreNamedWithLineAndColumn) {
  auto table = Table(60.0);
  table[3][1] = "abc";  // line 4: the header is line 1
  std::string e = ParseError(Text(table));
  EXPECT_NE(e.find("'run_th60.csv' line 4, column F_drive: 'abc' is not a number"), std::string::npos) << e;
  table = Table(60.0);
  table[7][5] = "nan";
  e = ParseError(Text(table));
  EXPECT_NE(e.find("'run_th60.csv' line 8, column depth_z: 'nan' is not finite"), std::string::npos) << e;
  table = Table(60.0);
  table[5][10] = "";
  e = ParseError(Text(table));
  EXPECT_NE(e.find("'run_th60.csv' line 6, column Fc_z: '' is not a number"), std::string::npos) << e;
  table = Table(60.0);
  table[9].pop_back();
  e = ParseError(Text(table));
  EXPECT_NE(e.find("'run_th60.csv' line 10: 19 cells, but the header has 20 columns"), std::string::npos) << e;
}

TEST(LammpsCsv, TimeMustIncrease) {
  auto table = Table(60.0);
  table[6][0] = table[5][0];
  std::string e = ParseError(Text(table));
  EXPECT_NE(e.find("'run_th60.csv' line 7, column t: t = 0.002 s does not increase (previous row: 0.002 s)"),
            std::string::npos)
      << e;
  table = Table(60.0);
  table[6][0] = "0.001";
  e = ParseError(Text(table));
  EXPECT_NE(e.find("line 7, column t: t = 0.001 s does not increase (previous row: 0.002 s)"), std::string::npos) << e;
}

TEST(LammpsCsv, AnglesOutsideTheRangeOrMissingAreNamed) {
  const std::string text = Text(Table(60.0));
  for (double bad : {0.0, -30.0, 90.5, 120.0}) {
    const std::string e = ParseError(text, "run_th60.csv", bad);
    EXPECT_NE(e.find("'run_th60.csv': drive angle = " + core::FormatNumber(bad) +
                     " deg (given) is out of range: expected (0, 90] deg"),
              std::string::npos)
        << e;
  }
  std::string e = ParseError(text, "run_th120.csv");
  EXPECT_NE(e.find("'run_th120.csv': drive angle = 120 deg (from the file name) is out of range: expected (0, 90]"),
            std::string::npos)
      << e;
  e = ParseError(text, "run.csv");
  EXPECT_NE(e.find("'run.csv': no drive angle: the file name has no _th<deg>"), std::string::npos) << e;
}

TEST(LammpsCsv, AnAngleTheMotionDisagreesWithIsRefused) {
  // The plate went down at 60 deg; the name says 30.
  std::string e = ParseError(Text(Table(60.0)), "run_th30.csv");
  // The first row past 1 mm is i = 4 (s = 1.6 mm), line 6.
  EXPECT_NE(e.find("'run_th30.csv' line 6 (t = 0.002 s): the plate moved along 60 deg below the horizontal "
                   "(dx_plate 0.0008 m, depth_z 0.001386 m), but the drive angle is 30 deg (from the file name)"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("expected within 2 deg of it"), std::string::npos) << e;
  e = ParseError(Text(Table(60.0)), "run_th60.csv", 63.0);
  EXPECT_NE(e.find("the drive angle is 63 deg (given)"), std::string::npos) << e;
  // Within the tolerance: 1.5 deg off passes.
  EXPECT_EQ(ParseError(Text(Table(60.0)), "run_th60.csv", 61.5), "");
  // A plate that has hardly moved (under 1 mm) says nothing about the angle.
  EXPECT_EQ(ParseError(Text(Table(60.0, 3)), "run_th30.csv"), "");
  // Pushed back behind its start, still on the axis: consistent.
  auto table = Table(60.0);
  for (std::size_t i = 15; i < table.size(); ++i) {
    table[i][4] = "-" + table[i][4];
    table[i][5] = "-" + table[i][5];
  }
  EXPECT_EQ(ParseError(Text(table)), "");
}

TEST(LammpsCsv, TheDriveMustStartOffAndBeAMagnitude) {
  auto table = Table(60.0);
  table[1][1] = "100";
  std::string e = ParseError(Text(table));
  EXPECT_NE(e.find("'run_th60.csv' line 2, column F_drive: 100 N at the first row (t = 0 s): expected at most 0.19 N "
                   "(0.001 of the peak 190 N); the recording must start before the drive's onset"),
            std::string::npos)
      << e;
  table = Table(60.0);
  table[5][1] = "-3";
  e = ParseError(Text(table));
  EXPECT_NE(e.find("'run_th60.csv' line 6, column F_drive: -3 N is out of range: expected [0, inf) N"),
            std::string::npos)
      << e;
  table = Table(60.0);
  for (std::size_t i = 1; i < table.size(); ++i) table[i][1] = "0";
  e = ParseError(Text(table));
  EXPECT_NE(e.find("'run_th60.csv', column F_drive: the drive is 0 N in every row"), std::string::npos) << e;
  e = ParseError(Text(Table(60.0, 1)));
  EXPECT_NE(e.find("'run_th60.csv' has 1 data row(s); at least 2 are needed"), std::string::npos) << e;
  // "-0", as the deck writes after the drive, is a zero magnitude.
  table = Table(60.0);
  table[19][1] = "-0";
  EXPECT_EQ(Parse(Text(table)).command_N.v[18].norm(), 0.0);
}

TEST(LammpsCsv, BlankLinesAndCarriageReturnsAreTolerated) {
  std::string text = Text(Table(60.0));
  std::string crlf;
  for (char ch : text) crlf += ch == '\n' ? std::string("\r\n") : std::string(1, ch);
  const PlateRecording r = Parse(crlf + "\n\n");
  EXPECT_EQ(r.command_N.size(), 20u);
  EXPECT_NEAR(r.terrain_N->v[19].z(), 76.0, 1e-12);
}

TEST(LammpsCsv, AFileThatCannotBeOpenedIsNamed) {
  const std::string e = ErrorOf([] { ReadLammpsIntrusionCsv("/nonexistent/run_th60.csv"); });
  EXPECT_NE(e.find("cannot open LAMMPS CSV '/nonexistent/run_th60.csv': No such file"), std::string::npos) << e;
}

const std::string kAnchors = std::string(GRANULAR_HOPPER_SOURCE_DIR) + "/../shared/anchors/lammps/out/";

bool Exists(const std::string& path) { return std::ifstream(path).good(); }

TEST(LammpsCsv, TheSixtyDegreeAnchorAlignsAlongItsAxis) {
  const std::string path = kAnchors + "intrude_n40k_th60_centered.csv";
  if (!Exists(path)) GTEST_SKIP() << path << " is not here";
  const PlateRecording r = ReadLammpsIntrusionCsv(path);
  ASSERT_EQ(r.command_N.size(), 241u);  // 0..0.12 s every 0.5 ms
  ASSERT_TRUE(r.terrain_N.has_value());
  const AlignedTrial a = Align(r, 1e-3);
  EXPECT_EQ(a.clock_offset_s, 0.0);
  ASSERT_EQ(a.t_s.size(), 121u);
  EXPECT_NEAR(DriveAngle(a) * 180.0 / M_PI, 60.0, 0.5);
  // The half sine's peak, 500 N at 50 ms; the end point (intrude_results.txt: dx 54.26 mm, depth 93.98 mm).
  EXPECT_NEAR(a.command_N[50].norm(), 500.0, 1e-9);
  EXPECT_NEAR(a.position_m.back().x(), 0.05425798, 1e-9);
  EXPECT_EQ(a.position_m.back().y(), 0.0);
  EXPECT_NEAR(a.position_m.back().z(), -0.09397757, 1e-9);
  // Window A (25-75 ms): the bed carries the drive upward (intrude_results.txt: mean Fc_z 485.7 N over the 0.5 ms
  // rows; these are the 1 ms ones) and resists the forward motion (friction on the bottom face, mu about 0.16).
  double fx = 0.0, fz = 0.0;
  int n = 0;
  for (std::size_t i = 25; i <= 75; ++i, ++n) {
    fx += (*a.terrain_N)[i].x();
    fz += (*a.terrain_N)[i].z();
  }
  EXPECT_NEAR(fz / n, 485.27, 0.01);
  EXPECT_NEAR(fx / n, -78.76, 0.01);
}

TEST(LammpsCsv, TheNinetyDegreeAnchorIsVertical) {
  const std::string path = kAnchors + "intrude_n40k_th90.csv";
  if (!Exists(path)) GTEST_SKIP() << path << " is not here";
  const AlignedTrial a = Align(ReadLammpsIntrusionCsv(path), 1e-3);
  EXPECT_NEAR(DriveAngle(a) * 180.0 / M_PI, 90.0, 1e-9);
  EXPECT_EQ(a.position_m.back().x(), 0.0);
  EXPECT_NEAR(a.position_m.back().z(), -0.09369153, 1e-9);
}

}  // namespace
}  // namespace granular_hopper::diagnosis
