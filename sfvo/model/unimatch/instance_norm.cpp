#include "sfvo/model/unimatch/instance_norm.h"

#include <torch/csrc/jit/frontend/tracer.h>

#include "sfvo/core/environment.h"

#ifdef SFVO_WITH_CUDA_KERNELS
#include <c10/cuda/CUDAGuard.h>
#include <c10/cuda/CUDAStream.h>

#include "sfvo/model/unimatch/instance_norm_cuda.h"
#endif

namespace sfvo::unimatch {
namespace {

constexpr double kInstanceNormEps = 1e-5;

// SFVO_PLAIN_INSTANCE_NORM=1 keeps LibTorch's kernels, so that a benchmark can time both in one run.
bool plain_instance_norm_requested() {
  static const bool plain = environment_flag("SFVO_PLAIN_INSTANCE_NORM");
  return plain;
}

}  // namespace

bool instance_norm_has_cuda_kernel() {
#ifdef SFVO_WITH_CUDA_KERNELS
  return true;
#else
  return false;
#endif
}

bool instance_norm_uses_cuda_kernel(const torch::Tensor& x) {
  if (!instance_norm_has_cuda_kernel() || plain_instance_norm_requested()) return false;
  if (!x.defined() || !x.is_cuda() || x.dim() != 4 || !x.is_contiguous()) return false;
  const auto dtype = x.scalar_type();
  if (dtype != torch::kFloat32 && dtype != torch::kFloat16 && dtype != torch::kBFloat16) return false;
  // The kernel has no backward, and a trace records tensor operations only (an export must run
  // wherever LibTorch does).
  if (c10::GradMode::is_enabled() && x.requires_grad()) return false;
  return !torch::jit::tracer::isTracing();
}

torch::Tensor instance_norm(const torch::Tensor& x, bool relu) {
  TORCH_CHECK(x.dim() == 4, "instance_norm: expected [B, C, H, W], got ", x.sizes());
#ifdef SFVO_WITH_CUDA_KERNELS
  if (instance_norm_uses_cuda_kernel(x)) {
    auto y = torch::empty_like(x);  // [B, C, H, W]
    const auto type = x.scalar_type() == torch::kFloat32   ? cuda::ElementType::kFloat32
                      : x.scalar_type() == torch::kFloat16 ? cuda::ElementType::kFloat16
                                                           : cuda::ElementType::kBFloat16;
    const c10::cuda::CUDAGuard guard(x.device());
    const char* error = cuda::launch_instance_norm(x.data_ptr(), y.data_ptr(), type, x.size(0) * x.size(1),
                                                   x.size(2) * x.size(3), static_cast<float>(kInstanceNormEps), relu,
                                                   c10::cuda::getCurrentCUDAStream().stream());
    TORCH_CHECK(error == nullptr, "instance_norm: the fused CUDA kernel did not launch: ", error);
    return y;
  }
#endif
  auto y = torch::nn::functional::instance_norm(x, torch::nn::functional::InstanceNormFuncOptions().eps(kInstanceNormEps));
  return relu ? y.relu_() : y;
}

}  // namespace sfvo::unimatch
