#pragma once

#include <Eigen/Geometry>
#include <torch/torch.h>

#include <limits>
#include <memory>

#include "sfvo/pipeline/correspondence_source.h"
#include "sfvo/solver/pnp.h"

namespace sfvo::pipeline {

struct OdometryOptions {
  /// The solver; decoupled by default (paper Alg. 1), with fewer iterations than in training as each
  /// frame is warm-started from the previous motion.
  PnpOptions solver = [] {
    PnpOptions o;
    o.iterations = 10;
    return o;
  }();
  /// Decoupled mode without a learned confidence: the rotation weight is c·σ((Z − Z0)/(s·Z0)) and
  /// the translation weight c·σ((Z0 − Z)/(s·Z0)), with c the source's confidence, Z the point depth,
  /// Z0 the median depth of the frame's correspondences and s this softness. Far points constrain
  /// rotation, near ones translation, which Alg. 1 needs to converge (see synthetic_problem.h).
  /// Coupled mode uses c alone.
  double depth_split_softness = 0.25;
  /// A frame is unhealthy below this weight mass (FramePair::weight_mass).
  double min_weight_mass = 0.005;
  /// A frame is unhealthy when either direction's share of forward-backward consistent flow
  /// (FramePair::flow_consistent_forward, _backward; NaN where not measured, never unhealthy)
  /// is below this (0: never). A pair whose two flows disagree almost everywhere has one of them
  /// wrong as a whole, and its solve with it; constant velocity is the safer guess.
  double min_flow_consistency = 0.0;
  /// Compute the 6x6 pose covariance from the normal equations at the solution.
  bool covariance = true;
  /// Also solve each frame from the identity and keep that solution when its confidence-weighted
  /// residual is lower than the warm-started one's: a wrong motion then seeds one frame, not every
  /// later one. Costs one more solve per frame.
  bool check_warm_start = true;
  /// Throws std::invalid_argument naming every field that violates its rule.
  void validate() const;
};

/// One frame's estimate: the motion from frame index-1 to frame index and its health.
struct FrameResult {
  size_t index = 0;              ///< frame t+1
  Eigen::Isometry3d T_w_c;       ///< pose of frame t+1 (left camera), chained
  Eigen::Isometry3d T_next_cur;  ///< the motion used (the solver's, or the previous one when unhealthy)
  bool solver_valid = false;     ///< PnpSolution::valid
  bool healthy = false;          ///< solver valid, finite, and enough weight mass
  bool warm_start_replaced = false;  ///< the solve from the identity had the lower residual
  int64_t correspondences = 0;   ///< forward + backward
  double weight_mass = 0.0;      ///< FramePair::weight_mass, in [0, 1]
  /// FramePair::flow_consistent_forward and _backward (NaN where the source does not measure them).
  double flow_consistent_forward = std::numeric_limits<double>::quiet_NaN();
  double flow_consistent_backward = std::numeric_limits<double>::quiet_NaN();
  double residual_px = 0.0;      ///< confidence-weighted mean angular residual × fx of the sequence's images
  /// 6x6 covariance of (rotation, translation) of T_next_cur, left perturbation (pose_covariance.h);
  /// zero when not computed or not valid.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  bool covariance_valid = false;
  StageTimings timings;
};

/// The stateful frame-to-frame runner: correspondences from a source, the bidirectional PnP warm-
/// started from the previous motion, and the chained trajectory T_w_c(t+1) = T_w_c(t)·T_next_cur^-1.
/// An unhealthy frame keeps the previous motion (constant velocity).
class Odometry {
 public:
  Odometry(const OdometryOptions& options, std::unique_ptr<CorrespondenceSource> source);
  /// Starts a trajectory at frame `index` with pose T_w_c (and zero motion).
  void reset(size_t index, const Eigen::Isometry3d& T_w_c);
  /// Estimates frame index+1 from frame index (the last one estimated or reset).
  /// Throws InputError from the source (missing frame or ground truth).
  FrameResult step(const dataset::StereoSequence& sequence);
  /// The most recent correspondences (for confidence overlays).
  const FramePair& last_pair() const { return last_pair_; }
  size_t index() const { return index_; }
  const Eigen::Isometry3d& pose() const { return T_w_c_; }
  const CorrespondenceSource& source() const { return *source_; }

 private:
  OdometryOptions options_;
  std::unique_ptr<CorrespondenceSource> source_;
  PnpSolver solver_;
  size_t index_ = 0;
  Eigen::Isometry3d T_w_c_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_next_cur_ = Eigen::Isometry3d::Identity();
  FramePair last_pair_;
};

}  // namespace sfvo::pipeline
