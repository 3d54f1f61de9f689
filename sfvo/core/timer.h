#pragma once

#include <torch/torch.h>

#include <chrono>

namespace sfvo {

/// Wall-clock stopwatch for benchmarks and progress reports. With a CUDA device it synchronizes
/// that device before reading the clock, so the time covers the queued kernels.
class Stopwatch {
 public:
  explicit Stopwatch(torch::Device device = torch::kCPU) : device_(device) { restart(); }

  void restart() {
    synchronize();
    start_ = std::chrono::steady_clock::now();
  }

  /// Seconds since construction or the last restart().
  double elapsed_s() {
    synchronize();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  void synchronize();

  torch::Device device_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace sfvo
