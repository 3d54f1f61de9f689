#include "sfvo/core/cuda_memory.h"

#ifdef SFVO_CUDA_MEMORY_STATS
#include <c10/cuda/CUDACachingAllocator.h>
#endif

namespace sfvo {

CudaMemoryPeaks cuda_memory_peaks(const torch::Device& device) {
  CudaMemoryPeaks peaks;
#ifdef SFVO_CUDA_MEMORY_STATS
  if (device.is_cuda()) {
    const auto stats = c10::cuda::CUDACachingAllocator::getDeviceStats(device.has_index() ? device.index() : 0);
    constexpr size_t kAggregate = 0;  // StatType::AGGREGATE: every pool
    peaks.allocated_mib = static_cast<double>(stats.allocated_bytes[kAggregate].peak) / (1 << 20);
    peaks.reserved_mib = static_cast<double>(stats.reserved_bytes[kAggregate].peak) / (1 << 20);
  }
#else
  (void)device;
#endif
  return peaks;
}

void reset_cuda_memory_peaks(const torch::Device& device) {
#ifdef SFVO_CUDA_MEMORY_STATS
  if (device.is_cuda()) {
    c10::cuda::CUDACachingAllocator::emptyCache();
    c10::cuda::CUDACachingAllocator::resetPeakStats(device.has_index() ? device.index() : 0);
  }
#else
  (void)device;
#endif
}

}  // namespace sfvo
