#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "sfvo/eval/trajectory.h"

namespace sfvo::eval {

/// How the poses of two trajectories are paired.
struct AssociationOptions {
  double max_time_diff_s = 0.01;  ///< Largest |t_gt - (t_est + offset)| accepted as a match (evo's default).
  double time_offset_s = 0.0;     ///< Added to the estimate's timestamps before matching.
};

/// Matched index pairs: gt.T_w_c[gt_index[k]] is compared with est.T_w_c[est_index[k]].
struct Association {
  std::vector<std::size_t> gt_index;
  std::vector<std::size_t> est_index;
  bool by_timestamp = false;  ///< False when paired by index (KITTI files have no time).
  std::size_t size() const { return gt_index.size(); }
};

/// Pairs the poses of ground truth and estimate. With timestamps on both sides this is evo's
/// associate_trajectories: for every pose of the shorter trajectory (the estimate when both have
/// equally many) the nearest timestamp of the longer one is taken if it is within max_time_diff_s.
/// Without timestamps on either side the poses pair by index and the lengths must agree.
/// Throws InputError naming the files when the lengths differ (by-index pairing) or when no
/// timestamps can be associated.
Association associate(const Trajectory& gt, const std::string& gt_path, const Trajectory& est,
                      const std::string& est_path, const AssociationOptions& options = {});

/// The poses of `trajectory` selected by `indices`, in that order (timestamps too, if present).
Trajectory select_poses(const Trajectory& trajectory, const std::vector<std::size_t>& indices);

}  // namespace sfvo::eval
