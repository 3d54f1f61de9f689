#pragma once

#include <Eigen/Core>

#include <string>

#include "sfvo/eval/trajectory.h"

namespace sfvo::eval {

/// Which transformation aligns the estimate onto the ground truth before the errors are taken.
enum class Alignment {
  kNone,  ///< Compare as given.
  kSe3,   ///< Rotation and translation (stereo / metric estimates; the default).
  kSim3,  ///< Rotation, translation and scale (monocular baselines).
};

/// Parses "none", "se3" or "sim3". Throws InputError naming `what` otherwise.
Alignment parse_alignment(const std::string& name, const std::string& what);

/// "none", "se3" or "sim3".
std::string to_string(Alignment alignment);

/// A similarity p -> scale * R * p + t.
struct Similarity3 {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double scale = 1.0;
};

/// Least-squares similarity that maps the points `source` onto `target` (Umeyama, PAMI 1991,
/// eqs. 34-43), with scale fixed to 1 unless `with_scale`.
/// Shapes: source and target [3, N], column k of each being corresponding points.
/// Throws InputError when N < 3 or the points are degenerate (the covariance has rank < 2, e.g. all
/// on one line), where the rotation is not determined.
Similarity3 umeyama_alignment(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, bool with_scale);

/// The similarity that aligns the positions of `est` onto those of `gt` (pose k with pose k).
/// Identity for Alignment::kNone. Throws as umeyama_alignment.
Similarity3 align_positions(const Trajectory& gt, const Trajectory& est, Alignment alignment);

/// The trajectory moved by the similarity: T_w_c -> [R * R_w_c, scale * R * t_w_c + t] (evo's
/// scale-then-transform). Timestamps are kept.
Trajectory transformed(const Trajectory& trajectory, const Similarity3& similarity);

}  // namespace sfvo::eval
