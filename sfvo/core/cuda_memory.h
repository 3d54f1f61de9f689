#pragma once

#include <torch/torch.h>

namespace sfvo {

/// LibTorch's caching allocator on a CUDA device, in MiB: the peaks of what tensors held
/// (allocated) and of what the allocator took from the device (reserved: what nvidia-smi counts
/// for the process, less the CUDA context). -1 for a CPU device or a build without CUDA.
struct CudaMemoryPeaks {
  double allocated_mib = -1.0;
  double reserved_mib = -1.0;
};

/// The peaks since the process started or since the last reset_cuda_memory_peaks.
CudaMemoryPeaks cuda_memory_peaks(const torch::Device& device);

/// Returns the cached blocks no tensor holds to the device (so that a measurement's reservation is
/// its own), then starts the peaks again from what is held now. No-op off CUDA.
void reset_cuda_memory_peaks(const torch::Device& device);

}  // namespace sfvo
