#pragma once

#include <torch/torch.h>

namespace sfvo::unimatch {

/// RAFT-style convex upsampling: each full-resolution pixel is a softmax-weighted combination of
/// the 3x3 coarse neighbours, scaled to full-resolution units.
/// Shapes: flow [B, D, h, w], mask [B, 9*K*K, h, w] -> [B, D, K*h, K*w].
torch::Tensor convex_upsample(const torch::Tensor& flow, const torch::Tensor& mask, int64_t factor);

/// The mask predictor of the convex upsampler, registered by UniMatch as `upsampler`
/// (keys upsampler.0, upsampler.2): [B, 2 + C, h, w] -> [B, 9*K*K, h, w].
torch::nn::Sequential make_upsampler(int64_t feature_channels, int64_t factor);

}  // namespace sfvo::unimatch
