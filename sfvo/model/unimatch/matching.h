#pragma once

#include <torch/torch.h>

namespace sfvo::unimatch {

/// Global matching for flow: softmax over the correlation of every pixel of feature0 with every
/// pixel of feature1, flow = expected match position - pixel position (in feature pixels).
/// With `bidirectional`, also the backward flow (1 -> 0) from the transposed correlation.
/// Shapes: feature0, feature1 [B, C, H, W] -> [B, 2, H, W], or [2B, 2, H, W] (forward then backward).
torch::Tensor global_correlation_softmax_flow(const torch::Tensor& feature0, const torch::Tensor& feature1,
                                              bool bidirectional);

/// Global matching for rectified stereo: softmax along the row, restricted to matches left of the
/// pixel (positive disparity). Shapes: left, right [B, C, H, W] -> disparity [B, 1, H, W], >= 0.
torch::Tensor global_correlation_softmax_stereo(const torch::Tensor& left, const torch::Tensor& right);

}  // namespace sfvo::unimatch
