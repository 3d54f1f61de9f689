#pragma once

// The launch of the fused layer-norm kernel, free of LibTorch so that nvcc compiles its
// translation unit alone (layer_norm.cpp is the LibTorch side).

#include <cstdint>

#include <cuda_runtime_api.h>

#include "sfvo/model/unimatch/cuda_elements.h"

namespace sfvo::unimatch::cuda {

/// Queues y = (x - mean) / sqrt(var + eps) * weight + bias over the last axis of `rows` contiguous
/// rows of `size` <= 1024 elements, on `stream`; statistics in float32 (biased variance, as
/// nn.LayerNorm's). x of `in_type`, y of `out_type` (float32 or in_type); weight and bias float32
/// [size]. Device pointers. Returns nullptr, or why nothing was launched.
const char* launch_layer_norm(const void* x, ElementType in_type, const float* weight, const float* bias, void* y,
                              ElementType out_type, int64_t rows, int64_t size, float eps, cudaStream_t stream);

}  // namespace sfvo::unimatch::cuda
