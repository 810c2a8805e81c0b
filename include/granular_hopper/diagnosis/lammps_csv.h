// LAMMPS plate-intrusion runs (the DEM anchors in ../shared/anchors/lammps/out) as plate recordings, so that the
// diagnosis can read them as real trials.
//
// The deck writes one row per output step with a header line naming the columns. It drives the plate along one axis
// d_W = (cos θ, 0, -sin θ), θ below the horizontal, pointing down and forward; F_drive [N] is the drive's magnitude
// along d_W, dx_plate and depth_z [m] the displacement of the plate's bottom-face centre from its rested start
// (forward, down), Fc_x/y/z [N] the contact force of the bed on the whole plate in the world frame. θ is not a
// column: it is given, or read from the file name ("..._th60_..." -> 60 deg).
#pragma once

#include <istream>
#include <optional>
#include <string>
#include <vector>

#include "granular_hopper/diagnosis/recording.h"

namespace granular_hopper::diagnosis {

/// The columns the conversion reads (others are ignored); the Fc_* ones only with terrain.
std::vector<std::string> LammpsIntrusionColumns(bool with_terrain);

/// The deck keeps the plate on its axis, so its displacement must point along d_W: once it has moved more than
/// kLammpsAxisCheckMin_m, a row whose displacement is more than kLammpsAxisToleranceDeg off the axis line means the
/// angle is wrong. The anchors agree to 1e-5 deg (the CSV's 7 digits).
inline constexpr double kLammpsAxisToleranceDeg = 2.0;
inline constexpr double kLammpsAxisCheckMin_m = 1e-3;

/// The number after the last "_th" in the file name ("intrude_n40k_th60_centered.csv" -> 60); nullopt if none.
std::optional<double> LammpsAngleFromName(const std::string& path);

/// Parses a CSV from `in`; `source` names it in every error and gives the angle when `angle_deg` is not set.
/// Streams /plate/command = F_drive d_W, /plate/pose = (dx_plate, 0, -depth_z) and, with_terrain,
/// /plate/terrain_wrench = (Fc_x, Fc_y, Fc_z), all stamped with t. Throws core::InvalidArgument naming source,
/// line, column and value: a missing column, a cell that is not a finite number, a row of the wrong length, t not
/// increasing, F_drive negative, the drive already on at the first row (alignment needs a sample before the onset),
/// an angle outside (0, 90] deg or none at all, or a plate that moved off the angle's axis.
PlateRecording ParseLammpsIntrusionCsv(std::istream& in, const std::string& source,
                                       std::optional<double> angle_deg = std::nullopt, bool with_terrain = true);

/// ParseLammpsIntrusionCsv of the file at `path`; also throws core::InvalidArgument if it cannot be opened.
PlateRecording ReadLammpsIntrusionCsv(const std::string& path, std::optional<double> angle_deg = std::nullopt,
                                      bool with_terrain = true);

}  // namespace granular_hopper::diagnosis
