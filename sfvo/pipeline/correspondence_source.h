#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <torch/torch.h>

#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "sfvo/dataset/stereo_sequence.h"
#include "sfvo/geometry/stereo_camera.h"
#include "sfvo/solver/pnp.h"

namespace sfvo::pipeline {

/// Seconds spent per named stage of one frame ("load", "disparity", "flow", "solve", ...), in order.
using StageTimings = std::vector<std::pair<std::string, double>>;

/// The weighted correspondences between frames t and t+1 of a sequence, compacted to the valid
/// pixels (batch 1). rotation_weights hold the source's confidence in [0, 1]. A learned model also
/// gives translation_weights, which the odometry uses as they are; without them (classic, gt) the
/// odometry runner splits the confidence into the solver's two weights by depth.
struct FramePair {
  Correspondences forward;   ///< X_t seen along b_{t+1}; points [1, N_f, 3], confidence [1, N_f]
  Correspondences backward;  ///< X_{t+1} seen along b_t; points [1, N_b, 3], confidence [1, N_b]
  StereoCamera camera;       ///< of the resolution the correspondences were made at
  /// The motion T_next_cur when the source solved it itself (an exported model runs the PnP inside):
  /// R [1, 3, 3], t [1, 3] float64 CPU, and whether the solver marked it valid. Undefined otherwise:
  /// the odometry solves.
  torch::Tensor R_next_cur, t_next_cur;
  bool solution_valid = false;
  /// The summed confidence of both directions over all 2·H·W pixels, before any subsampling: the
  /// share of the image the source trusts, in [0, 1].
  double weight_mass = 0.0;
  /// The shares of frame t's and frame t+1's pixels whose flow passes the forward-backward check
  /// (flow_consistency.h), in [0, 1]; NaN from a source that does not measure it (classic, gt).
  double flow_consistent_forward = std::numeric_limits<double>::quiet_NaN();
  double flow_consistent_backward = std::numeric_limits<double>::quiet_NaN();
  /// Forward confidence per pixel of frame t at that resolution, CV_32FC1 in [0, 1] (0 invalid),
  /// and frame t's left image there (CV_8UC1 or CV_8UC3), for the --save-confidence overlays.
  cv::Mat confidence;
  cv::Mat image;
};

/// Where the correspondences come from: classic stereo matching and optical flow, the dataset's
/// ground truth, or an exported SFVO model (NetworkCorrespondences). Sources keep the per-frame
/// data of the last frame so that frame t+1's work is reused as frame t of the next pair.
class CorrespondenceSource {
 public:
  virtual ~CorrespondenceSource() = default;
  /// "classic", "gt", ...
  virtual std::string name() const = 0;
  /// Correspondences between frames i and i+1 of `sequence`; appends its stage timings.
  /// Throws InputError naming the file when a frame or its ground truth is missing or unreadable.
  virtual FramePair pair(const dataset::StereoSequence& sequence, size_t i, StageTimings& timings) = 0;
  /// The odometry's previous motion, before each pair(): a source that solves warm-starts from it.
  virtual void set_warm_start(const Eigen::Isometry3d& T_next_cur) { (void)T_next_cur; }
};

/// Keeps the valid entries of a dense direction (batch 1), at most max_points of them (0: all)
/// taken at evenly spaced indices, with their confidence as rotation_weights and, when given, the
/// translation confidence as translation_weights (a learned model's second map).
/// Shapes: points, bearings [1, HW, 3]; valid, confidence, translation_confidence [1, HW] -> [1, N, 3], [1, N].
Correspondences compact_direction(const torch::Tensor& points, const torch::Tensor& bearings, const torch::Tensor& valid,
                                  const torch::Tensor& confidence, int64_t max_points,
                                  const torch::Tensor& translation_confidence = {});

}  // namespace sfvo::pipeline
