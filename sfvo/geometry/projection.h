#pragma once

#include <torch/torch.h>

namespace sfvo {

/// Pinhole geometry on batched tensors. Intrinsics are [B, 4] = (fx, fy, cx, cy) in pixels of the
/// resolution at hand (StereoCamera::scaled gives the 1/8 ones). Pixel (u, v) is the centre of
/// column u, row v.

/// Pixel centres of an H x W image, [H, W, 2] with (u, v) = (column, row).
torch::Tensor pixel_grid(int64_t height, int64_t width, const torch::TensorOptions& options);

/// Normalized coordinates (x, y, 1) = ((u - cx)/fx, (v - cy)/fy, 1). Shapes: pixels [B, N, 2] -> [B, N, 3].
torch::Tensor normalized_coordinates(const torch::Tensor& pixels, const torch::Tensor& intrinsics);

/// Unit bearing vectors b = u / |u| for u = (x, y, 1). Shapes: pixels [B, N, 2] -> [B, N, 3].
torch::Tensor bearing_vectors(const torch::Tensor& pixels, const torch::Tensor& intrinsics);

/// 3D points X = Z (x, y, 1) of every pixel. Shapes: depth [B, H, W], intrinsics [B, 4] -> [B, H, W, 3].
torch::Tensor back_project(const torch::Tensor& depth, const torch::Tensor& intrinsics);

/// Pixels (u, v) of points X with Z > min_depth; `in_front` is false (and the pixel finite) elsewhere.
/// Shapes: X [B, N, 3], intrinsics [B, 4] -> pixels [B, N, 2], in_front [B, N].
struct Projection {
  torch::Tensor pixels;
  torch::Tensor in_front;
};
Projection project(const torch::Tensor& X, const torch::Tensor& intrinsics, double min_depth = 1e-6);

/// Metric depth from disparity, Z = fx * b / d, and where it is valid.
struct DepthMap {
  torch::Tensor depth;  ///< [B, H, W], metres; 0 where invalid
  torch::Tensor valid;  ///< [B, H, W], bool
};

/// Z = fx * baseline / disparity. Invalid (depth 0, valid false) where the disparity is below
/// min_disparity or not finite; neither inf nor NaN leaves it, and its gradient is finite.
/// Shapes: disparity [B, H, W] (or [B, 1, H, W]), fx [B], baseline_m [B].
DepthMap disparity_to_depth(const torch::Tensor& disparity, const torch::Tensor& fx, const torch::Tensor& baseline_m,
                            double min_disparity);

}  // namespace sfvo
