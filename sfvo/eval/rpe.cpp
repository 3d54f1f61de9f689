#include "sfvo/eval/rpe.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "sfvo/eval/rotation_angle.h"

namespace sfvo::eval {

RelativePoseErrors relative_pose_errors(const Trajectory& gt, const Trajectory& est, std::size_t delta_frames) {
  if (gt.size() != est.size() || delta_frames == 0) {
    throw std::invalid_argument("relative_pose_errors: expected equally long trajectories and delta >= 1, got " +
                                std::to_string(gt.size()) + ", " + std::to_string(est.size()) + " poses, delta " +
                                std::to_string(delta_frames));
  }
  constexpr double kRadToDeg = 180.0 / M_PI;
  RelativePoseErrors errors;
  for (std::size_t k = 0; k + delta_frames < gt.size(); k += delta_frames) {
    // Eigen's Isometry inverse is the transpose-based one, like evo's se3_inverse.
    const Eigen::Isometry3d gt_k_next = gt.T_w_c[k].inverse() * gt.T_w_c[k + delta_frames];
    const Eigen::Isometry3d est_k_next = est.T_w_c[k].inverse() * est.T_w_c[k + delta_frames];
    const Eigen::Isometry3d E = gt_k_next.inverse() * est_k_next;
    // The rotation vector's length is the angle (rotation_angle_rad's): one quaternion per pair.
    const Eigen::Vector3d rotation_deg = rotation_vector_rad(E.linear()) * kRadToDeg;
    errors.translation_m.push_back(E.translation().norm());
    errors.rotation_deg.push_back(rotation_deg.norm());
    errors.translation_xyz_m.push_back(E.translation());
    errors.rotation_xyz_deg.push_back(rotation_deg);
  }
  return errors;
}

}  // namespace sfvo::eval
