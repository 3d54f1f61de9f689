#pragma once

#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace sfvo::eval {

/// The trajectory file formats sfvo_eval reads (and, for kitti and tum, writes).
enum class TrajectoryFormat {
  kKitti,  ///< 12 numbers per line: the 3x4 row-major [R | t] of T_w_c; no timestamps.
  kTum,    ///< "timestamp tx ty tz qx qy qz qw", space separated, '#' comments.
  kEuroc,  ///< EuRoC ASL ground-truth csv: "timestamp_ns, px, py, pz, qw, qx, qy, qz, ..." ('#' header).
};

/// A sequence of poses T_w_c (camera or body frame c into the trajectory's world frame w), with
/// timestamps for the formats that carry them.
/// Frames: T_w_c[i] maps points of frame c at pose i into w. Units: metres, seconds.
/// The linear part of T_w_c is stored as read (KITTI files written in float precision are not
/// exactly orthonormal); the metrics use the same algebra as evo and the KITTI devkit on it.
struct Trajectory {
  std::vector<double> timestamps_s;          ///< Empty for formats without time (KITTI), else one per pose.
  std::vector<Eigen::Isometry3d> T_w_c;      ///< One pose per line of the file.

  /// Number of poses.
  std::size_t size() const { return T_w_c.size(); }
  /// True when every pose has a timestamp.
  bool has_timestamps() const { return !T_w_c.empty() && timestamps_s.size() == T_w_c.size(); }
  /// Position of pose i in the world frame, in metres.
  Eigen::Vector3d position(std::size_t i) const { return T_w_c[i].translation(); }
};

/// Parses "kitti", "tum" or "euroc". Throws InputError naming `what` (e.g. "--format") otherwise.
TrajectoryFormat parse_trajectory_format(const std::string& name, const std::string& what);

/// The lower-case name of a format ("kitti", "tum", "euroc").
std::string to_string(TrajectoryFormat format);

}  // namespace sfvo::eval
