#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include "sfvo/eval/trajectory.h"

namespace sfvo::eval {

/// The segment lengths and start spacing of the KITTI odometry benchmark.
struct KittiMetricOptions {
  std::vector<double> lengths_m = {100, 200, 300, 400, 500, 600, 700, 800};
  std::size_t step_frames = 10;
};

/// The KITTI odometry benchmark's errors, averaged over all segments together as the devkit does.
struct KittiOdometryErrors {
  double t_err_percent = 0.0;          ///< mean over segments of |t(E)| / length, times 100
  double r_err_deg_per_100m = 0.0;     ///< mean over segments of angle(E) / length, in deg per 100 m
  std::size_t segments = 0;
};

/// The official KITTI odometry metric (devkit evaluate_odometry.cpp): a segment starts every
/// step_frames poses and ends at the first pose whose ground-truth path length from the start
/// exceeds the segment length; E = (T_est,a^-1 T_est,b)^-1 (T_gt,a^-1 T_gt,b) with general 4x4
/// inverses, rotation error acos(clamp((tr R(E) - 1) / 2, -1, 1)), both divided by the length.
/// Returns nullopt when the trajectory is too short for any segment. Poses pair by index
/// (equal lengths; throws std::invalid_argument otherwise).
std::optional<KittiOdometryErrors> kitti_odometry_errors(const Trajectory& gt, const Trajectory& est,
                                                         const KittiMetricOptions& options = {});

}  // namespace sfvo::eval
