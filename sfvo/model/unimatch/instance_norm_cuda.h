#pragma once

// The launch of the fused instance-norm kernel, free of LibTorch so that nvcc compiles its
// translation unit alone (instance_norm.cpp is the LibTorch side).

#include <cstdint>

#include <cuda_runtime_api.h>

#include "sfvo/model/unimatch/cuda_elements.h"

namespace sfvo::unimatch::cuda {

/// Queues y = (x - mean) / sqrt(var + eps) per plane, then max(y, 0) where `relu`, on `stream`:
/// `planes` contiguous planes of `plane_size` elements each (NCHW: planes = N C, plane_size = H W).
/// Statistics in float32 whatever the element type; the variance is the biased one, as
/// nn.InstanceNorm2d's. x and y are device pointers and may be the same. Returns nullptr, or the
/// CUDA error text of a failed launch.
const char* launch_instance_norm(const void* x, void* y, ElementType type, int64_t planes, int64_t plane_size,
                                 float eps, bool relu, cudaStream_t stream);

}  // namespace sfvo::unimatch::cuda
