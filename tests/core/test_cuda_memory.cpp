// The allocator's peaks: absent off CUDA, and on CUDA they follow what tensors hold.
#include <catch2/catch.hpp>

#include "sfvo/core/cuda_memory.h"
#include "tests/support.h"

TEST_CASE("CUDA memory peaks are -1 for the CPU", "[core]") {
  sfvo::reset_cuda_memory_peaks(torch::kCPU);  // a no-op there
  const auto peaks = sfvo::cuda_memory_peaks(torch::kCPU);
  CHECK(peaks.allocated_mib == -1.0);
  CHECK(peaks.reserved_mib == -1.0);
}

TEST_CASE("on CUDA the peaks count a tensor while it lives and start again at a reset", "[core][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  const torch::Device cuda(torch::kCUDA, 0);
  sfvo::reset_cuda_memory_peaks(cuda);
  // What earlier cases in this process left: live tensors, and the segments that hold them, which
  // an empty cache keeps.
  const auto before = sfvo::cuda_memory_peaks(cuda);
  {
    const auto block = torch::empty({64 << 20}, torch::TensorOptions().device(cuda).dtype(torch::kFloat32));  // 256 MiB
    const auto peaks = sfvo::cuda_memory_peaks(cuda);
    CHECK(peaks.allocated_mib - before.allocated_mib >= 255.0);
    CHECK(peaks.reserved_mib >= peaks.allocated_mib);
  }
  sfvo::reset_cuda_memory_peaks(cuda);  // the block is gone, and its cached memory with it
  const auto after = sfvo::cuda_memory_peaks(cuda);
  CHECK(after.allocated_mib < before.allocated_mib + 1.0);
  CHECK(after.reserved_mib < before.reserved_mib + 255.0);
}
