#pragma once

// The launch of the fused solver kernel, free of LibTorch so that nvcc compiles its translation
// unit alone (fused_pnp.cpp is the LibTorch side).

#include <cuda_runtime_api.h>

#include "sfvo/solver/fused_pnp_core.h"

namespace sfvo::fused {

/// Queues the whole K-iteration solve of every problem on `stream`: one thread block per problem,
/// no host synchronisation (capturable in a CUDA graph). Returns nullptr, or the CUDA error text
/// of a failed launch. All pointers are device pointers.
const char* launch_on_cuda(const ProblemView<float>& problems, cudaStream_t stream);
const char* launch_on_cuda(const ProblemView<double>& problems, cudaStream_t stream);

}  // namespace sfvo::fused
