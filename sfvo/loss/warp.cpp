#include "sfvo/loss/warp.h"

namespace F = torch::nn::functional;

namespace sfvo::loss {

Warped warp_by_flow(const torch::Tensor& image, const torch::Tensor& flow) {
  TORCH_CHECK(image.dim() == 4 && flow.dim() == 4 && flow.size(1) == 2 && flow.size(0) == image.size(0) &&
                  flow.size(2) == image.size(2) && flow.size(3) == image.size(3),
              "warp_by_flow: expected image [B, C, H, W] and flow [B, 2, H, W], got ", image.sizes(), " and ",
              flow.sizes());
  TORCH_CHECK(image.scalar_type() == flow.scalar_type() && image.device() == flow.device(),
              "warp_by_flow: expected image and flow of one dtype and device, got ", image.scalar_type(), " on ",
              image.device(), " and ", flow.scalar_type(), " on ", flow.device());
  const int64_t H = image.size(2), W = image.size(3);
  const auto options = flow.options();
  const torch::Tensor xs = torch::arange(W, options).view({1, 1, W}).expand({1, H, W});
  const torch::Tensor ys = torch::arange(H, options).view({1, H, 1}).expand({1, H, W});
  const torch::Tensor x = xs + flow.select(1, 0);  // [B, H, W] sample positions in pixels
  const torch::Tensor y = ys + flow.select(1, 1);
  // align_corners = true puts -1 and 1 on the centres of the first and last pixels.
  const double sx = W > 1 ? 2.0 / static_cast<double>(W - 1) : 0.0;
  const double sy = H > 1 ? 2.0 / static_cast<double>(H - 1) : 0.0;
  const torch::Tensor grid = torch::stack({x * sx - 1, y * sy - 1}, -1);  // [B, H, W, 2]
  Warped warped;
  warped.image = F::grid_sample(image, grid,
                                F::GridSampleFuncOptions().mode(torch::kBilinear).padding_mode(torch::kZeros).align_corners(true));
  const torch::Tensor inside = (x >= 0) & (x <= static_cast<double>(W - 1)) & (y >= 0) & (y <= static_cast<double>(H - 1));
  warped.in_bounds = inside.unsqueeze(1).to(image.scalar_type());  // [B, 1, H, W]
  return warped;
}

Warped warp_by_disparity(const torch::Tensor& right, const torch::Tensor& disparity) {
  TORCH_CHECK(disparity.dim() == 4 && disparity.size(1) == 1,
              "warp_by_disparity: expected disparity [B, 1, H, W], got ", disparity.sizes());
  const torch::Tensor flow = torch::cat({-disparity, torch::zeros_like(disparity)}, 1);  // [B, 2, H, W]
  return warp_by_flow(right, flow);
}

}  // namespace sfvo::loss
