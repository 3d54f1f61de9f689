#pragma once

#include <torch/torch.h>

namespace sfvo {

/// The thresholds of the forward-backward check (UnFlow, Meister et al. 2018, eq. 5): a flow
/// vector f(p) is consistent when |f(p) + b(p + f(p))|² < alpha1·(|f(p)|² + |b(p + f(p))|²) + alpha2.
/// Units: alpha1 is a ratio; alpha2 is in squared pixels of the grid the flows are given at.
struct FlowConsistencyOptions {
  /// The tolerance that grows with the motion (large flows err more in absolute terms).
  double alpha1 = 0.01;
  /// The tolerance of a flow near zero. UnFlow's 0.5 is in full-resolution pixels²; SFVO's flow is
  /// at 1/8, where the same number is 0.71 px at 1/8 (5.7 px at full resolution). Transposed
  /// literally (0.5 / 64) it would sit far below the error of this model's good pixels (median
  /// 0.3-0.5 px at 1/8 on held-out data, docs/results.md session 34), so most of the image would
  /// fail; 0.5 at 1/8 sits just above that noise and far below the failures the check is for
  /// (4-12 px at 1/8, 16-144 px²).
  double alpha2 = 0.5;
  /// Throws std::invalid_argument naming every field that violates its rule (finite and >= 0).
  void validate() const;
};

/// Where each direction's flow is consistent with the other's, and the consistent share.
struct FlowConsistency {
  torch::Tensor forward;         ///< [B, 1, H, W] bool, over pixels of frame t
  torch::Tensor backward;        ///< [B, 1, H, W] bool, over pixels of frame t+1
  torch::Tensor forward_share;   ///< [B] of flow's dtype: the share of frame t's pixels consistent
  torch::Tensor backward_share;  ///< [B]: the same for frame t+1
};

/// The forward-backward consistency of two flow fields between frames t and t+1: the backward
/// flow is sampled bilinearly at each forward flow's end p + f(p) (and the forward flow at each
/// backward flow's end) and the pair is checked as FlowConsistencyOptions says. A pixel is
/// inconsistent where its flow is not finite, where its end leaves the image (outside
/// [-0.5, W-0.5] x [-0.5, H-0.5], the rule of dense_correspondences), or where a non-finite vector
/// of the other field enters its sample; neither NaN nor inf reaches the outputs.
/// Shapes: flow_fw, flow_bw [B, 2, H, W] (channel 0 u right, 1 v down), pixels, floating point.
/// Throws c10::Error naming the argument on a shape mismatch, std::invalid_argument on bad options.
FlowConsistency flow_consistency(const torch::Tensor& flow_fw, const torch::Tensor& flow_bw,
                                 const FlowConsistencyOptions& options);

}  // namespace sfvo
