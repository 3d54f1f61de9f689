#include "sfvo/geometry/dense_correspondences.h"

#include "sfvo/geometry/projection.h"

namespace sfvo {
namespace {

torch::Tensor as_bhw(const torch::Tensor& disparity, const char* name) {
  TORCH_CHECK((disparity.dim() == 3) || (disparity.dim() == 4 && disparity.size(1) == 1),
              "dense_correspondences: expected ", name, " of shape [B, H, W] or [B, 1, H, W], got ", disparity.sizes());
  return disparity.dim() == 4 ? disparity.squeeze(1) : disparity;
}

}  // namespace

DenseDirection dense_direction(const torch::Tensor& disparity_in, const torch::Tensor& flow,
                               const torch::Tensor& intrinsics, const torch::Tensor& baseline_m,
                               double min_disparity) {
  const auto disparity = as_bhw(disparity_in, "disparity");  // [B, H, W]
  const int64_t B = disparity.size(0), H = disparity.size(1), W = disparity.size(2);
  TORCH_CHECK(flow.dim() == 4 && flow.size(0) == B && flow.size(1) == 2 && flow.size(2) == H && flow.size(3) == W,
              "dense_correspondences: expected flow of shape [", B, ", 2, ", H, ", ", W, "], got ", flow.sizes());
  TORCH_CHECK(intrinsics.dim() == 2 && intrinsics.size(0) == B && intrinsics.size(1) == 4,
              "dense_correspondences: expected intrinsics of shape [", B, ", 4], got ", intrinsics.sizes());
  TORCH_CHECK(baseline_m.dim() == 1 && baseline_m.size(0) == B, "dense_correspondences: expected baseline_m of shape [",
              B, "], got ", baseline_m.sizes());

  const auto depth = disparity_to_depth(disparity, intrinsics.select(1, 0), baseline_m, min_disparity);
  const auto points = back_project(depth.depth, intrinsics).reshape({B, H * W, 3});  // [B, HW, 3]

  // Non-finite flow is replaced before any arithmetic so that its gradient stays finite too.
  const auto flow_finite = torch::isfinite(flow).all(1);                                       // [B, H, W]
  const auto flow_safe = torch::where(flow_finite.unsqueeze(1), flow, torch::zeros_like(flow));  // [B, 2, H, W]
  const auto grid = pixel_grid(H, W, flow.options());                                          // [H, W, 2]
  const auto target = grid.unsqueeze(0) + flow_safe.permute({0, 2, 3, 1});                     // [B, H, W, 2]
  const auto u = target.select(3, 0), v = target.select(3, 1);
  const auto inside = (u >= -0.5) & (u <= W - 0.5) & (v >= -0.5) & (v <= H - 0.5);
  const auto bearings = bearing_vectors(target.reshape({B, H * W, 2}), intrinsics);  // [B, HW, 3]

  DenseDirection out;
  out.valid = (depth.valid & flow_finite & inside).reshape({B, H * W});
  const auto valid3 = out.valid.unsqueeze(-1);
  out.points = torch::where(valid3, points, torch::zeros_like(points));
  auto unit_z = torch::zeros_like(bearings);
  unit_z.select(2, 2).fill_(1.0);
  out.bearings = torch::where(valid3, bearings, unit_z);
  return out;
}

DenseCorrespondences dense_correspondences(const torch::Tensor& disparity_t, const torch::Tensor& disparity_next,
                                           const torch::Tensor& flow_fw, const torch::Tensor& flow_bw,
                                           const torch::Tensor& intrinsics, const torch::Tensor& baseline_m,
                                           double min_disparity) {
  const auto d_t = as_bhw(disparity_t, "disparity_t");
  const auto d_next = as_bhw(disparity_next, "disparity_next");
  TORCH_CHECK(d_t.sizes() == d_next.sizes(), "dense_correspondences: expected disparity_next of shape ", d_t.sizes(),
              " (as disparity_t), got ", d_next.sizes());
  DenseCorrespondences out;
  out.forward = dense_direction(d_t, flow_fw, intrinsics, baseline_m, min_disparity);
  out.backward = dense_direction(d_next, flow_bw, intrinsics, baseline_m, min_disparity);
  return out;
}

}  // namespace sfvo
