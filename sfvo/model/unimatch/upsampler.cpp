#include "sfvo/model/unimatch/upsampler.h"

namespace sfvo::unimatch {

torch::Tensor convex_upsample(const torch::Tensor& flow, const torch::Tensor& mask, int64_t factor) {
  TORCH_CHECK(flow.dim() == 4 && mask.dim() == 4 && mask.size(0) == flow.size(0) &&
                  mask.size(1) == 9 * factor * factor && mask.size(2) == flow.size(2) && mask.size(3) == flow.size(3),
              "convex_upsample: expected flow [B, D, h, w] and mask [B, ", 9 * factor * factor, ", h, w], got ",
              flow.sizes(), " and ", mask.sizes());
  const int64_t b = flow.size(0), d = flow.size(1), h = flow.size(2), w = flow.size(3);
  const auto weights = torch::softmax(mask.view({b, 1, 9, factor, factor, h, w}), 2);  // [B, 1, 9, K, K, h, w]
  namespace F = torch::nn::functional;
  const auto neighbours = F::unfold(flow * static_cast<double>(factor), F::UnfoldFuncOptions({3, 3}).padding(1))
                              .view({b, d, 9, 1, 1, h, w});  // [B, D, 9, 1, 1, h, w]
  const auto up = (weights * neighbours).sum(2);            // [B, D, K, K, h, w]
  return up.permute({0, 1, 4, 2, 5, 3}).reshape({b, d, factor * h, factor * w});
}

torch::nn::Sequential make_upsampler(int64_t feature_channels, int64_t factor) {
  return torch::nn::Sequential(torch::nn::Conv2d(torch::nn::Conv2dOptions(2 + feature_channels, 256, 3).padding(1)),
                               torch::nn::ReLU(torch::nn::ReLUOptions(true)),
                               torch::nn::Conv2d(torch::nn::Conv2dOptions(256, factor * factor * 9, 1)));
}

}  // namespace sfvo::unimatch
