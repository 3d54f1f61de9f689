#pragma once

#include <cstddef>

#include "sfvo/eval/statistics.h"
#include "sfvo/eval/trajectory.h"

namespace sfvo::eval {

/// How far the estimate moves along the true motion, frame to frame, as a share of the true
/// length: s_k = t_est . t_gt / |t_gt|^2 for the relative motions between poses k and k + delta
/// (those of relative_pose_errors). 1 is the right length; under 1, steps too short, which the
/// error's norm alone does not tell apart from steps in the wrong direction. Session 37: learned
/// flow shrunk toward zero gave KITTI-layout models medians of 0.34-0.88.
struct TranslationScale {
  ErrorStatistics share;           ///< of s_k over the pairs that move (count 0: none does)
  std::size_t still_pairs = 0;     ///< pairs left out: true motion under the threshold
};

/// Pairs whose true translation is shorter than `min_motion_m` are left out (their share is
/// noise over nothing). Both trajectories must have the same length and delta_frames >= 1
/// (std::invalid_argument).
TranslationScale translation_scale(const Trajectory& gt, const Trajectory& est, std::size_t delta_frames = 1,
                                   double min_motion_m = 1e-3);

}  // namespace sfvo::eval
