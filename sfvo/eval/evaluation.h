#pragma once

#include <optional>
#include <string>
#include <vector>

#include "sfvo/eval/association.h"
#include "sfvo/eval/axis_errors.h"
#include "sfvo/eval/kitti_metrics.h"
#include "sfvo/eval/statistics.h"
#include "sfvo/eval/trajectory.h"
#include "sfvo/eval/translation_scale.h"
#include "sfvo/eval/umeyama.h"

namespace sfvo::eval {

/// Everything that decides how an estimate is compared with its ground truth.
struct EvaluationOptions {
  Alignment alignment = Alignment::kSe3;
  AssociationOptions association;
  std::size_t rpe_delta_frames = 1;
  KittiMetricOptions kitti;
};

/// The metrics of one estimate against one ground truth, with the matched, aligned trajectories
/// they were computed from (for plots).
struct EvaluationResult {
  Alignment alignment = Alignment::kSe3;
  Similarity3 alignment_transform;     ///< Maps the estimate's world frame onto the ground truth's.
  std::size_t matched_poses = 0;
  bool associated_by_timestamp = false;
  ErrorStatistics ate_m;               ///< Translation ATE after alignment, metres.
  ErrorStatistics rpe_translation_m;   ///< count 0 when fewer than two poses matched.
  ErrorStatistics rpe_rotation_deg;
  AxisErrors rpe_axes;                 ///< The same RPE by axis of the camera frame.
  /// The estimate's frame-to-frame translation along the true one, as a share of its length. With
  /// sim3 alignment the estimate's scale is corrected first, so a uniform scale error does not show.
  TranslationScale rpe_translation_scale;
  std::optional<KittiOdometryErrors> kitti;  ///< nullopt when the path is shorter than every segment.
  std::vector<double> ate_errors_m;    ///< Per matched pose.
  Trajectory gt;                       ///< Matched ground truth poses.
  Trajectory est_aligned;              ///< Matched estimate poses, aligned.
};

/// Associates, aligns (the estimate onto the ground truth) and computes ATE, RPE and the KITTI
/// odometry metric. RPE and the KITTI metric are taken on the aligned estimate: for se3/none that
/// is the raw estimate's relative motion; for sim3 it is the scale-corrected one (as evo does
/// with --align --correct_scale).
/// Throws InputError (naming the paths) for unassociable inputs, a degenerate alignment, or figures
/// that would come out inf or NaN (finite positions too large to square, such as 1e200 m).
EvaluationResult evaluate_trajectories(const Trajectory& gt, const std::string& gt_path, const Trajectory& est,
                                       const std::string& est_path, const EvaluationOptions& options = {});

/// Reads both files (see read_trajectory) and evaluates them: the library entry point of sfvo_eval.
EvaluationResult evaluate_files(const std::string& gt_path, TrajectoryFormat gt_format, const std::string& est_path,
                                TrajectoryFormat est_format, const EvaluationOptions& options = {});

}  // namespace sfvo::eval
