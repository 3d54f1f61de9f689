#pragma once

#include <torch/torch.h>

namespace sfvo::unimatch {

/// nn.InstanceNorm2d's defaults (no affine terms, no running statistics, eps 1e-5), then ReLU
/// where `relu`. Shapes: [B, C, H, W] -> the same.
///
/// On CUDA, for inference (no gradient wanted, not under a TorchScript trace) of a contiguous
/// float32, float16 or bfloat16 tensor, one fused kernel computes it: one pass for the
/// statistics, one for the output, in place of batch norm's three kernels and the separate ReLU.
/// Everywhere else (the CPU, training, export) it is LibTorch's instance_norm.
torch::Tensor instance_norm(const torch::Tensor& x, bool relu);

/// Whether instance_norm(x, ...) takes the fused kernel.
bool instance_norm_uses_cuda_kernel(const torch::Tensor& x);

}  // namespace sfvo::unimatch
