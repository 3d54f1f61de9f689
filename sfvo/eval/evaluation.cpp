#include "sfvo/eval/evaluation.h"

#include "sfvo/eval/ate.h"
#include "sfvo/eval/rpe.h"
#include "sfvo/eval/trajectory_io.h"

namespace sfvo::eval {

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
  result.kitti = kitti_odometry_errors(result.gt, result.est_aligned, options.kitti);
  return result;
}

EvaluationResult evaluate_files(const std::string& gt_path, TrajectoryFormat gt_format, const std::string& est_path,
                                TrajectoryFormat est_format, const EvaluationOptions& options) {
  const Trajectory gt = read_trajectory(gt_path, gt_format);
  const Trajectory est = read_trajectory(est_path, est_format);
  return evaluate_trajectories(gt, gt_path, est, est_path, options);
}

}  // namespace sfvo::eval
