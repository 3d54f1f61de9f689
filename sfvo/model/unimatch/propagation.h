#pragma once

#include <torch/torch.h>

namespace sfvo::unimatch {

/// Flow propagation by self-attention on the image features: each pixel's output is the
/// attention-weighted mean of all pixels' flow (or disparity). Keys: q_proj, k_proj.
/// Keeps the official quirk key = k_proj(q_proj(x)): the released weights were trained with it.
class SelfAttnPropagationImpl : public torch::nn::Module {
 public:
  explicit SelfAttnPropagationImpl(int64_t in_channels);

  /// Shapes: feature [B, C, H, W], flow [B, D, H, W] (D = 2 flow, 1 disparity) -> [B, D, H, W].
  torch::Tensor forward(const torch::Tensor& feature, const torch::Tensor& flow);

 private:
  torch::nn::Linear q_proj{nullptr}, k_proj{nullptr};
};
TORCH_MODULE(SelfAttnPropagation);

}  // namespace sfvo::unimatch
