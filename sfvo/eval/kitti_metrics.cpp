#include "sfvo/eval/kitti_metrics.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace sfvo::eval {

std::optional<KittiOdometryErrors> kitti_odometry_errors(const Trajectory& gt, const Trajectory& est,
                                                         const KittiMetricOptions& options) {
  if (gt.size() != est.size() || options.step_frames == 0) {
    throw std::invalid_argument("kitti_odometry_errors: expected equally long trajectories and step >= 1, got " +
                                std::to_string(gt.size()) + ", " + std::to_string(est.size()) + " poses, step " +
                                std::to_string(options.step_frames));
  }
  // Cumulative ground-truth path length at each pose (the devkit's trajectoryDistances).
  std::vector<double> distance_m(gt.size(), 0.0);
  for (std::size_t i = 1; i < gt.size(); ++i) {
    distance_m[i] = distance_m[i - 1] + (gt.position(i) - gt.position(i - 1)).norm();
  }

  double t_err_sum = 0.0, r_err_sum = 0.0;
  std::size_t segments = 0;
  for (std::size_t first = 0; first < gt.size(); first += options.step_frames) {
    for (double length_m : options.lengths_m) {
      // First pose strictly farther than length_m along the path (lastFrameFromSegmentLength).
      const auto it = std::upper_bound(distance_m.begin() + static_cast<std::ptrdiff_t>(first), distance_m.end(),
                                       distance_m[first] + length_m);
      if (it == distance_m.end()) continue;
      const std::size_t last = static_cast<std::size_t>(it - distance_m.begin());
      // General inverses, as the devkit's Matrix::inv: the stored rotation blocks of float-precision
      // files are not exactly orthonormal, and the trace-based angle below is sensitive to that.
      const Eigen::Matrix4d delta_gt = gt.T_w_c[first].matrix().inverse() * gt.T_w_c[last].matrix();
      const Eigen::Matrix4d delta_est = est.T_w_c[first].matrix().inverse() * est.T_w_c[last].matrix();
      const Eigen::Matrix4d error = delta_est.inverse() * delta_gt;
      const double cos_angle = std::clamp(0.5 * (error.topLeftCorner<3, 3>().trace() - 1.0), -1.0, 1.0);
      r_err_sum += std::acos(cos_angle) / length_m;
      t_err_sum += error.topRightCorner<3, 1>().norm() / length_m;
      ++segments;
    }
  }
  if (segments == 0) return std::nullopt;
  KittiOdometryErrors result;
  result.segments = segments;
  result.t_err_percent = 100.0 * t_err_sum / static_cast<double>(segments);
  result.r_err_deg_per_100m = 100.0 * (180.0 / M_PI) * r_err_sum / static_cast<double>(segments);
  return result;
}

}  // namespace sfvo::eval
