#include "sfvo/eval/evaluation.h"

#include "sfvo/eval/ate.h"
#include "sfvo/eval/rpe.h"
#include "sfvo/eval/translation_scale.h"
#include "sfvo/eval/trajectory_io.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "sfvo/core/error.h"

namespace sfvo::eval {
namespace {

bool finite(const ErrorStatistics& s) {
  for (double v : {s.rmse, s.mean, s.median, s.std, s.min, s.max}) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

double largest_position_m(const Trajectory& trajectory) {
  double largest = 0;
  for (const auto& T : trajectory.T_w_c) largest = std::max(largest, T.translation().cwiseAbs().maxCoeff());
  return largest;
}

// Finite poses can still overflow the figures: a position of 1e200 m squares to inf (found by
// fuzz/fuzz_evaluation.cpp). Such a result is refused rather than printed as inf or NaN.
void require_finite_figures(const EvaluationResult& result, const std::string& gt_path, const std::string& est_path) {
  const bool kitti_finite =
      !result.kitti || (std::isfinite(result.kitti->t_err_percent) && std::isfinite(result.kitti->r_err_deg_per_100m));
  if (finite(result.ate_m) && finite(result.rpe_translation_m) && finite(result.rpe_rotation_deg) &&
      finite(result.rpe_translation_scale.share) && kitti_finite)
    return;
  std::ostringstream message;
  message << gt_path << " and " << est_path << ": expected finite errors, got inf or NaN (largest position coordinate "
          << largest_position_m(result.gt) << " m in the ground truth, " << largest_position_m(result.est_aligned)
          << " m in the aligned estimate)";
  throw InputError(message.str());
}

}  // namespace

EvaluationResult evaluate_trajectories(const Trajectory& gt, const std::string& gt_path, const Trajectory& est,
                                       const std::string& est_path, const EvaluationOptions& options) {
  const Association association = associate(gt, gt_path, est, est_path, options.association);
  EvaluationResult result;
  result.alignment = options.alignment;
  result.matched_poses = association.size();
  result.associated_by_timestamp = association.by_timestamp;
  result.gt = select_poses(gt, association.gt_index);
  const Trajectory est_matched = select_poses(est, association.est_index);
  result.alignment_transform = align_positions(result.gt, est_matched, options.alignment);
  result.est_aligned = transformed(est_matched, result.alignment_transform);

  result.ate_errors_m = absolute_translation_errors(result.gt, result.est_aligned);
  result.ate_m = compute_statistics(result.ate_errors_m);
  const RelativePoseErrors rpe = relative_pose_errors(result.gt, result.est_aligned, options.rpe_delta_frames);
  result.rpe_translation_m = compute_statistics(rpe.translation_m);
  result.rpe_rotation_deg = compute_statistics(rpe.rotation_deg);
  result.rpe_axes = axis_errors(rpe);
  result.rpe_translation_scale = translation_scale(result.gt, result.est_aligned, options.rpe_delta_frames);
  result.kitti = kitti_odometry_errors(result.gt, result.est_aligned, options.kitti);
  require_finite_figures(result, gt_path, est_path);
  return result;
}

EvaluationResult evaluate_files(const std::string& gt_path, TrajectoryFormat gt_format, const std::string& est_path,
                                TrajectoryFormat est_format, const EvaluationOptions& options) {
  const Trajectory gt = read_trajectory(gt_path, gt_format);
  const Trajectory est = read_trajectory(est_path, est_format);
  return evaluate_trajectories(gt, gt_path, est, est_path, options);
}

}  // namespace sfvo::eval
