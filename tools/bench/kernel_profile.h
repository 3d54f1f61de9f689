#pragma once

// LibTorch's Kineto profiler around a piece of work, for `sfvo_bench e2e --profile`: which kernels
// and operators a frame's GPU time goes to (tools/gpu/summarise_trace.py sums the trace by name).

#include <torch/torch.h>

#include <functional>
#include <string>

namespace sfvo::bench {

/// True where record_trace works: LibTorch 2.x (its C++ profiler API; 1.13's differs), unless built
/// with SFVO_BENCH_PROFILER=OFF.
bool kernel_profiler_available();

/// Runs `work` under the profiler (CPU operators, and CUDA kernels when `device` is CUDA) and writes
/// the Chrome trace JSON to `path`. Throws InputError where kernel_profiler_available() is false.
void record_trace(const std::string& path, const torch::Device& device, const std::function<void()>& work);

}  // namespace sfvo::bench
