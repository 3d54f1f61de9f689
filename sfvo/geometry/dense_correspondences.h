#pragma once

#include <torch/torch.h>

namespace sfvo {

/// The 3D-2D correspondences of one temporal direction, one per source pixel (row-major).
/// Shapes: points, bearings [B, HW, 3]; valid [B, HW] bool. Invalid entries hold finite values
/// (points 0, bearing (0, 0, 1)).
struct DenseDirection {
  torch::Tensor points;    ///< source-frame 3D points, metres
  torch::Tensor bearings;  ///< unit bearings in the target frame through the flow's end pixel
  torch::Tensor valid;     ///< disparity large enough and the flow's end inside the target image
};

/// Both directions between frames t and t+1.
struct DenseCorrespondences {
  DenseDirection forward;   ///< X_t at pixel u of frame t, seen at u + flow_fw(u) in frame t+1
  DenseDirection backward;  ///< X_{t+1} at pixel u of frame t+1, seen at u + flow_bw(u) in frame t
};

/// Dense bidirectional correspondences from stereo disparity and optical flow (paper §III-B):
/// depth Z = fx·b/d, X = back_project(Z) at pixel u, bearing through u + flow(u) in the other frame.
/// A pixel is invalid where its disparity is below min_disparity or not finite, or its flow leaves
/// the image (end pixel outside [-0.5, W-0.5] x [-0.5, H-0.5]) or is not finite.
/// Differentiable in disparity and flow; neither NaN nor inf leaves it, in values or gradients.
/// Shapes: disparity_t, disparity_next [B, H, W] (or [B, 1, H, W]), pixels; flow_fw, flow_bw
/// [B, 2, H, W] (u right, v down), pixels; intrinsics [B, 4] at this resolution; baseline_m [B].
/// Throws c10::Error naming the argument on a shape mismatch.
DenseCorrespondences dense_correspondences(const torch::Tensor& disparity_t, const torch::Tensor& disparity_next,
                                           const torch::Tensor& flow_fw, const torch::Tensor& flow_bw,
                                           const torch::Tensor& intrinsics, const torch::Tensor& baseline_m,
                                           double min_disparity);

/// One direction of dense_correspondences: points of the source frame (from its disparity) seen
/// through `flow` in the target frame. Shapes as above.
DenseDirection dense_direction(const torch::Tensor& disparity, const torch::Tensor& flow,
                               const torch::Tensor& intrinsics, const torch::Tensor& baseline_m,
                               double min_disparity);

}  // namespace sfvo
