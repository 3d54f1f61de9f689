#pragma once

#include <torch/torch.h>

namespace sfvo::loss {

/// An image resampled at displaced pixel positions, and where those positions fell inside it.
struct Warped {
  torch::Tensor image;      ///< [B, C, H, W]; zeros where out of bounds
  torch::Tensor in_bounds;  ///< [B, 1, H, W] float 0/1: the sample position lay within [0, W-1] x [0, H-1]
};

/// Samples `image` at x + flow(x) (bilinear, align_corners = true): warped(x) = image(x + flow(x)).
/// Units: flow in pixels of the image's resolution, channel 0 horizontal, 1 vertical.
/// Shapes: image [B, C, H, W], flow [B, 2, H, W] on the same device and dtype.
Warped warp_by_flow(const torch::Tensor& image, const torch::Tensor& flow);

/// Samples the right image for each left pixel at x - d(x) (rectified stereo, left-view disparity).
/// Shapes: right [B, C, H, W], disparity [B, 1, H, W] in pixels (>= 0 for points in front).
Warped warp_by_disparity(const torch::Tensor& right, const torch::Tensor& disparity);

}  // namespace sfvo::loss
