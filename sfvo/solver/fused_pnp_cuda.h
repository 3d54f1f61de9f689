#pragma once

// The launch of the fused solver kernels, free of LibTorch so that nvcc compiles their
// translation unit alone (fused_pnp.cpp is the LibTorch side).

#include <cstddef>

#include <cuda_runtime_api.h>

#include "sfvo/solver/fused_pnp_core.h"

namespace sfvo::fused {

/// Thread blocks that share one problem: enough for one correspondence per thread and direction,
/// at most 32; 1 for problems of up to 256 correspondences a direction.
int blocks_per_problem(int64_t correspondences);

/// Bytes of zero-initialised device scratch that launch_on_cuda needs for `batch` problems over
/// `blocks` blocks each (none for one block).
std::size_t workspace_bytes(int64_t batch, int blocks);

/// Queues the whole K-iteration solve of every problem on `stream`, with no host synchronisation
/// (capturable in a CUDA graph). With one block per problem it is one kernel; with more, the
/// blocks of a problem sum its correspondences and the last of them to finish takes the rotation
/// and translation step: K + 1 kernels. `workspace` is workspace_bytes(...) of zeroed device
/// memory (null for one block) and is left zeroed for the next call. Returns nullptr, or the CUDA
/// error text of a failed launch. All pointers are device pointers.
const char* launch_on_cuda(const ProblemView<float>& problems, int blocks, void* workspace, cudaStream_t stream);
const char* launch_on_cuda(const ProblemView<double>& problems, int blocks, void* workspace, cudaStream_t stream);

}  // namespace sfvo::fused
