#pragma once

#include <string>

#include "sfvo/eval/trajectory.h"

namespace sfvo::eval {

/// Reads a trajectory file in the given format.
/// KITTI: 12 numbers per line (3x4 row-major T_w_c); TUM: "t tx ty tz qx qy qz qw"; EuRoC: the ASL
/// ground-truth csv, of which the first 8 columns (timestamp in ns, position, quaternion w first)
/// are used. Empty lines and lines starting with '#' are skipped.
/// Throws InputError "<path>:<line>: expected ..., got ..." for a wrong number of columns, a
/// malformed or non-finite number, a quaternion that cannot be normalised, a KITTI rotation block
/// that is not a rotation, timestamps that do not increase, or a file with no poses.
Trajectory read_trajectory(const std::string& path, TrajectoryFormat format);

/// Writes the KITTI pose format (12 numbers per line), atomically: readers never see a partial file.
/// Throws InputError naming the path when it cannot be written.
void write_kitti_trajectory(const std::string& path, const Trajectory& trajectory);

/// Writes the TUM format ("t tx ty tz qx qy qz qw", seconds with 9 decimals), atomically.
/// Throws InputError naming the path when the trajectory has no timestamps or it cannot be written.
void write_tum_trajectory(const std::string& path, const Trajectory& trajectory);

}  // namespace sfvo::eval
