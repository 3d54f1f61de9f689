#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "sfvo/eval/trajectory.h"

namespace sfvo::eval {

/// Per-pair relative pose errors.
struct RelativePoseErrors {
  std::vector<double> translation_m;   ///< |t(E_k)|
  std::vector<double> rotation_deg;    ///< angle(R(E_k)) in degrees
  /// t(E_k) and the rotation vector of R(E_k) in degrees: the errors by axis of the camera frame
  /// (E_k lives in the ground truth's frame k + delta, which for small errors is the estimate's).
  std::vector<Eigen::Vector3d> translation_xyz_m;
  std::vector<Eigen::Vector3d> rotation_xyz_deg;
};

/// Relative pose error between poses k and k + delta_frames, for k = 0, delta, 2 delta, ... (evo's
/// RPE with consecutive pairs): E = (T_gt,k^-1 T_gt,k+d)^-1 (T_est,k^-1 T_est,k+d), the rigid
/// inverses taken with the transposed rotation block as evo does.
/// Both trajectories must have the same length and delta_frames >= 1 (throws std::invalid_argument).
RelativePoseErrors relative_pose_errors(const Trajectory& gt, const Trajectory& est, std::size_t delta_frames = 1);

}  // namespace sfvo::eval
