#pragma once

#include <torch/torch.h>

namespace sfvo::loss {

/// Mean of `values` over the entries where `mask` > 0, broadcasting mask against values.
/// An empty mask gives 0 with a finite (zero) gradient, and masked-out entries never reach the
/// result, not even as NaN * 0.
/// Shapes: mask broadcastable to values' shape; returns a 0-dim tensor of values' dtype.
torch::Tensor masked_mean(const torch::Tensor& values, const torch::Tensor& mask);

}  // namespace sfvo::loss
