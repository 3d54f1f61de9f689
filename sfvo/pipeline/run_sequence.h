#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "sfvo/dataset/stereo_sequence.h"
#include "sfvo/eval/trajectory.h"
#include "sfvo/pipeline/odometry.h"

namespace sfvo::pipeline {

/// What sfvo_infer writes while it runs a sequence. Every file is rewritten atomically every
/// `flush_every` frames and at the end (also on an error or a stop request), so a crash leaves
/// complete files of the frames done so far.
struct RunOptions {
  std::string trajectory_path;  ///< required
  eval::TrajectoryFormat format = eval::TrajectoryFormat::kKitti;  ///< kKitti or kTum
  size_t max_frames = 0;         ///< frames to process including the first (0: all)
  /// The sequence's ground truth of the same frames, camera and format (when it has one), so that
  /// sfvo_eval compares like with like (e.g. KITTI colour camera 2 against poses given for cam0).
  std::string ground_truth_path;
  /// Per frame: stage seconds, CSV "frame,<stage>_s...,total_s".
  std::string timing_path;
  /// Per frame: "frame valid c00 c01 ... c05 c11 ... c55", the 21 upper-triangle entries row by
  /// row of the 6x6 covariance of T_next_cur in the order (rx, ry, rz, tx, ty, tz), rad and m.
  std::string covariance_path;
  /// Per frame: CSV "frame,solver_valid,healthy,correspondences,weight_mass,residual_px,
  /// warm_start_replaced,flow_consistent_fw,flow_consistent_bw" (the last two nan where not measured).
  std::string health_path;
  /// Forward confidence of each frame pair as a colour overlay on frame t: DIR/<t, 6 digits>.png.
  std::string confidence_dir;
  size_t flush_every = 20;
  bool progress = true;          ///< a progress bar on stderr
  const std::atomic<bool>* stop = nullptr;  ///< set (e.g. by SIGINT) to end after the current frame
  /// Called once, right after the first frame pair: the pair in which cuDNN's autotuner tries each
  /// convolution's algorithms and CUDA graphs are captured, so that a caller can tell that warm-up's
  /// cost (its peak memory, say) from the steady state's.
  std::function<void()> after_first_pair;
};

struct RunSummary {
  size_t frames = 0;          ///< poses written (including the first)
  size_t healthy_frames = 0;  ///< frame pairs whose solution was used
  /// Frame pairs whose weight mass was not finite: a network gave NaN or inf confidence (damaged
  /// weights, or inputs far outside training); they are unhealthy and kept out of the mean.
  size_t nonfinite_weight_frames = 0;
  double mean_weight_mass = 0.0;  ///< over frame pairs with a finite weight mass
  size_t warm_starts_replaced = 0;  ///< frame pairs solved better from the identity (check_warm_start)
  double mean_residual_px = 0.0;  ///< over healthy frames
  double seconds = 0.0;
  bool interrupted = false;
  std::vector<std::pair<std::string, double>> mean_stage_s;  ///< per stage, over frame pairs
};

/// Runs the odometry over a sequence from frame 0 (started at the ground-truth pose of frame 0
/// when there is one, else at identity) and writes the files of `options`.
/// Throws InputError (naming the file) for a missing or unreadable frame after writing what is done.
RunSummary run_sequence(const dataset::StereoSequence& sequence, Odometry& odometry, const RunOptions& options);

/// One line: frames, healthy fraction, weight mass (and how many were not finite), residual, frame
/// rate.
std::string to_string(const RunSummary& summary);

}  // namespace sfvo::pipeline
