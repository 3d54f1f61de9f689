#include "sfvo/geometry/projection.h"

namespace sfvo {
namespace {

void check_intrinsics(const torch::Tensor& intrinsics, int64_t batch, const char* caller) {
  TORCH_CHECK(intrinsics.dim() == 2 && intrinsics.size(1) == 4 && intrinsics.size(0) == batch, caller,
              ": expected intrinsics [", batch, ", 4], got ", intrinsics.sizes());
}

// [B, 1, 1] views of fx, fy, cx, cy for broadcasting over [B, N].
std::array<torch::Tensor, 4> split_intrinsics(const torch::Tensor& intrinsics) {
  return {intrinsics.select(1, 0).view({-1, 1}), intrinsics.select(1, 1).view({-1, 1}),
          intrinsics.select(1, 2).view({-1, 1}), intrinsics.select(1, 3).view({-1, 1})};
}

}  // namespace

torch::Tensor pixel_grid(int64_t height, int64_t width, const torch::TensorOptions& options) {
  const auto rows = torch::arange(height, options);
  const auto cols = torch::arange(width, options);
  const auto grid = torch::meshgrid({rows, cols}, "ij");
  return torch::stack({grid[1], grid[0]}, -1);  // [H, W, 2]
}

torch::Tensor normalized_coordinates(const torch::Tensor& pixels, const torch::Tensor& intrinsics) {
  TORCH_CHECK(pixels.dim() == 3 && pixels.size(2) == 2, "normalized_coordinates: expected pixels [B, N, 2], got ",
              pixels.sizes());
  check_intrinsics(intrinsics, pixels.size(0), "normalized_coordinates");
  const auto [fx, fy, cx, cy] = split_intrinsics(intrinsics);
  const auto x = (pixels.select(2, 0) - cx) / fx;
  const auto y = (pixels.select(2, 1) - cy) / fy;
  return torch::stack({x, y, torch::ones_like(x)}, -1);
}

torch::Tensor bearing_vectors(const torch::Tensor& pixels, const torch::Tensor& intrinsics) {
  const auto u = normalized_coordinates(pixels, intrinsics);
  // |u| >= 1 because its last coordinate is 1: the division is always safe.
  return u / u.norm(2, -1, true);
}

torch::Tensor back_project(const torch::Tensor& depth, const torch::Tensor& intrinsics) {
  TORCH_CHECK(depth.dim() == 3, "back_project: expected depth [B, H, W], got ", depth.sizes());
  const int64_t B = depth.size(0), H = depth.size(1), W = depth.size(2);
  const auto pixels = pixel_grid(H, W, depth.options()).view({1, H * W, 2}).expand({B, H * W, 2});
  const auto u = normalized_coordinates(pixels, intrinsics);  // [B, HW, 3]
  return (u * depth.reshape({B, H * W, 1})).view({B, H, W, 3});
}

Projection project(const torch::Tensor& X, const torch::Tensor& intrinsics, double min_depth) {
  TORCH_CHECK(X.dim() == 3 && X.size(2) == 3, "project: expected X [B, N, 3], got ", X.sizes());
  check_intrinsics(intrinsics, X.size(0), "project");
  const auto [fx, fy, cx, cy] = split_intrinsics(intrinsics);
  const auto Z = X.select(2, 2);
  const auto in_front = Z > min_depth;
  const auto Z_safe = torch::where(in_front, Z, torch::ones_like(Z));
  const auto u = torch::where(in_front, fx * X.select(2, 0) / Z_safe + cx, torch::zeros_like(Z));
  const auto v = torch::where(in_front, fy * X.select(2, 1) / Z_safe + cy, torch::zeros_like(Z));
  return {torch::stack({u, v}, -1), in_front};
}

DepthMap disparity_to_depth(const torch::Tensor& disparity, const torch::Tensor& fx, const torch::Tensor& baseline_m,
                            double min_disparity) {
  auto d = disparity;
  if (d.dim() == 4) {
    TORCH_CHECK(d.size(1) == 1, "disparity_to_depth: expected disparity [B, 1, H, W], got ", d.sizes());
    d = d.squeeze(1);
  }
  TORCH_CHECK(d.dim() == 3, "disparity_to_depth: expected disparity [B, H, W], got ", disparity.sizes());
  TORCH_CHECK(fx.dim() == 1 && fx.size(0) == d.size(0) && baseline_m.sizes() == fx.sizes(),
              "disparity_to_depth: expected fx and baseline_m [", d.size(0), "], got ", fx.sizes(), " and ",
              baseline_m.sizes());
  TORCH_CHECK(min_disparity > 0, "disparity_to_depth: expected min_disparity > 0, got ", min_disparity);
  const auto valid = torch::isfinite(d) & (d >= min_disparity);
  const auto d_safe = torch::where(valid, d, torch::ones_like(d));
  const auto focal_baseline = (fx * baseline_m).view({-1, 1, 1});
  const auto depth = torch::where(valid, focal_baseline / d_safe, torch::zeros_like(d));
  return {depth, valid};
}

}  // namespace sfvo
