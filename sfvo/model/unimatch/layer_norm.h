#pragma once

#include <torch/torch.h>

namespace sfvo::unimatch {

/// norm->forward(x): nn.LayerNorm over the last axis, in the dtype LibTorch would give (float32
/// under CUDA autocast, which runs layer_norm in float32; otherwise x's). Shapes: [..., C] -> same.
///
/// On CUDA, for inference (no gradient wanted, not under a TorchScript trace) of a contiguous
/// float32, float16 or bfloat16 x with C <= 1024 and float32 affine parameters, one fused kernel
/// computes it, reading 16-bit inputs as they are instead of after autocast's cast to float32.
/// Everywhere else it is the module's forward.
torch::Tensor layer_norm(const torch::Tensor& x, torch::nn::LayerNorm& norm);

/// Whether layer_norm(x, norm) takes the fused kernel.
bool layer_norm_uses_cuda_kernel(const torch::Tensor& x, torch::nn::LayerNorm& norm);

}  // namespace sfvo::unimatch
