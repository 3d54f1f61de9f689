#pragma once

// The one place where LibTorch 1.13 (Debian, CPU) and LibTorch 2.x (PyTorch's bundled build, CUDA)
// differ for this project. Everything else uses APIs present in both.

#include <torch/torch.h>
#include <torch/version.h>

#define SFVO_TORCH_AT_LEAST(major, minor) \
  (TORCH_VERSION_MAJOR > (major) || (TORCH_VERSION_MAJOR == (major) && TORCH_VERSION_MINOR >= (minor)))

namespace sfvo::compat {

/// "1.13.1" etc., for logs and checkpoint metadata.
inline std::string torch_version() { return TORCH_VERSION; }

/// True where at::scaled_dot_product_attention exists (LibTorch 2.0 and later).
constexpr bool kHasScaledDotProductAttention = SFVO_TORCH_AT_LEAST(2, 0);

/// True when this process can run CUDA kernels (a CUDA build of LibTorch and a visible GPU).
inline bool cuda_available() { return torch::cuda::is_available(); }

/// Waits for the kernels queued on a CUDA device (torch::cuda::synchronize exists in both versions;
/// on a CPU-only build it throws, so callers only reach it with a CUDA device).
inline void cuda_synchronize(const torch::Device& device) {
  torch::cuda::synchronize(device.has_index() ? device.index() : -1);
}


}  // namespace sfvo::compat

#include <ATen/autocast_mode.h>
#include <c10/core/impl/LocalDispatchKeySet.h>

namespace sfvo::compat {

/// Runs CUDA ops under autocast to `dtype` (kBFloat16 or kHalf) for the guard's lifetime, like
/// Python's `torch.autocast('cuda', dtype)`; restores the previous state on destruction.
class CudaAutocastGuard {
 public:
  explicit CudaAutocastGuard(at::ScalarType dtype) {
#if SFVO_TORCH_AT_LEAST(2, 4)
    previous_enabled_ = at::autocast::is_autocast_enabled(at::kCUDA);
    previous_dtype_ = at::autocast::get_autocast_dtype(at::kCUDA);
    at::autocast::set_autocast_enabled(at::kCUDA, true);
    at::autocast::set_autocast_dtype(at::kCUDA, dtype);
#else
    previous_enabled_ = at::autocast::is_enabled();
    previous_dtype_ = at::autocast::get_autocast_gpu_dtype();
    at::autocast::set_enabled(true);
    at::autocast::set_autocast_gpu_dtype(dtype);
#endif
    at::autocast::increment_nesting();
  }
  ~CudaAutocastGuard() {
    if (at::autocast::decrement_nesting() == 0) at::autocast::clear_cache();
#if SFVO_TORCH_AT_LEAST(2, 4)
    at::autocast::set_autocast_enabled(at::kCUDA, previous_enabled_);
    at::autocast::set_autocast_dtype(at::kCUDA, previous_dtype_);
#else
    at::autocast::set_enabled(previous_enabled_);
    at::autocast::set_autocast_gpu_dtype(previous_dtype_);
#endif
  }
  CudaAutocastGuard(const CudaAutocastGuard&) = delete;
  CudaAutocastGuard& operator=(const CudaAutocastGuard&) = delete;

 private:
  bool previous_enabled_ = false;
  at::ScalarType previous_dtype_ = at::kHalf;
};

/// Whether a CUDA op dispatched here runs under autocast: enabled (CudaAutocastGuard) and not
/// excluded from dispatch (unimatch::FullPrecisionScope).
inline bool cuda_autocast_active() {
#if SFVO_TORCH_AT_LEAST(2, 4)
  const bool enabled = at::autocast::is_autocast_enabled(at::kCUDA);
#else
  const bool enabled = at::autocast::is_enabled();
#endif
  return enabled && !c10::impl::tls_is_dispatch_key_excluded(c10::DispatchKey::AutocastCUDA);
}

/// Turns CUDA autocast off for the guard's lifetime (geometry and the solver's SVD stay float32
/// inside a mixed-precision forward pass); restores the previous state on destruction.
class CudaAutocastPause {
 public:
  CudaAutocastPause() {
#if SFVO_TORCH_AT_LEAST(2, 4)
    previous_enabled_ = at::autocast::is_autocast_enabled(at::kCUDA);
    at::autocast::set_autocast_enabled(at::kCUDA, false);
#else
    previous_enabled_ = at::autocast::is_enabled();
    at::autocast::set_enabled(false);
#endif
  }
  ~CudaAutocastPause() {
#if SFVO_TORCH_AT_LEAST(2, 4)
    at::autocast::set_autocast_enabled(at::kCUDA, previous_enabled_);
#else
    at::autocast::set_enabled(previous_enabled_);
#endif
  }
  CudaAutocastPause(const CudaAutocastPause&) = delete;
  CudaAutocastPause& operator=(const CudaAutocastPause&) = delete;

 private:
  bool previous_enabled_ = false;
};

}  // namespace sfvo::compat

#ifdef SFVO_CUDA_GRAPHS  // sfvo/core/cuda_graph.cpp only: a CUDA build of LibTorch 2.x
#include <ATen/cuda/CUDAGraph.h>
#include <c10/cuda/CUDACachingAllocator.h>

namespace sfvo::compat {

/// The id of a fresh private memory pool for one CUDA graph capture, kept by the caller so that it
/// can undo a capture that throws (abandon_capture_pool).
using CapturePool = decltype(at::cuda::graph_pool_handle());
inline CapturePool new_capture_pool() { return at::cuda::graph_pool_handle(); }

/// After a capture that threw between capture_begin and a successful capture_end: stops the caching
/// allocator from sending allocations to the capture's pool and hands the pool back. CUDAGraph's own
/// reset does neither for a capture that never ended, and while a capture stays registered,
/// LibTorch 2.11's emptyCache skips the default pool: every later emptyCache of the process was a
/// no-op (test_cuda_memory after test_cuda_graph's aborted capture, H100, session 28).
inline void abandon_capture_pool(c10::DeviceIndex device, CapturePool pool) {
#if SFVO_TORCH_AT_LEAST(2, 3)
  try {
    c10::cuda::CUDACachingAllocator::endAllocateToPool(device, pool);
  } catch (const c10::Error&) {  // capture_end had got that far
  }
  try {
    c10::cuda::CUDACachingAllocator::releasePool(device, pool);
  } catch (const c10::Error&) {
  }
#else
  // Earlier versions name these steps differently (notifyCapture...); not handled.
  (void)device;
  (void)pool;
#endif
}

}  // namespace sfvo::compat
#endif
