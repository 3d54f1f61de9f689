#include "sfvo/model/unimatch/layer_norm.h"

#include <torch/csrc/jit/frontend/tracer.h>

#include "sfvo/core/environment.h"
#include "sfvo/core/torch_compat.h"

#ifdef SFVO_WITH_CUDA_KERNELS
#include <c10/cuda/CUDAGuard.h>
#include <c10/cuda/CUDAStream.h>

#include "sfvo/model/unimatch/layer_norm_cuda.h"
#endif

namespace sfvo::unimatch {
namespace {

// SFVO_PLAIN_LAYER_NORM=1 keeps LibTorch's kernels, so that a benchmark can time both in one run.
bool plain_layer_norm_requested() {
  static const bool plain = environment_flag("SFVO_PLAIN_LAYER_NORM");
  return plain;
}

bool is_kernel_dtype(torch::ScalarType dtype) {
  return dtype == torch::kFloat32 || dtype == torch::kFloat16 || dtype == torch::kBFloat16;
}

bool needs_gradient(const torch::Tensor& t) { return t.defined() && t.requires_grad(); }

#ifdef SFVO_WITH_CUDA_KERNELS
cuda::ElementType element_type(torch::ScalarType dtype) {
  return dtype == torch::kFloat32   ? cuda::ElementType::kFloat32
         : dtype == torch::kFloat16 ? cuda::ElementType::kFloat16
                                    : cuda::ElementType::kBFloat16;
}
#endif

}  // namespace

bool layer_norm_uses_cuda_kernel(const torch::Tensor& x, torch::nn::LayerNorm& norm) {
#ifndef SFVO_WITH_CUDA_KERNELS
  return false;
#endif
  if (plain_layer_norm_requested()) return false;
  if (!x.defined() || !x.is_cuda() || x.dim() < 1 || !x.is_contiguous() || !is_kernel_dtype(x.scalar_type())) return false;
  const auto& shape = norm->options.normalized_shape();
  const auto& weight = norm->weight;
  const auto& bias = norm->bias;
  if (shape.size() != 1 || shape[0] != x.size(-1) || x.size(-1) > 1024 || !norm->options.elementwise_affine()) return false;
  for (const auto* p : {&weight, &bias}) {
    if (!p->defined() || p->scalar_type() != torch::kFloat32 || p->device() != x.device() || !p->is_contiguous()) return false;
  }
  if (c10::GradMode::is_enabled() && (needs_gradient(x) || needs_gradient(weight) || needs_gradient(bias))) return false;
  return !torch::jit::tracer::isTracing();
}

torch::Tensor layer_norm(const torch::Tensor& x, torch::nn::LayerNorm& norm) {
#ifdef SFVO_WITH_CUDA_KERNELS
  if (layer_norm_uses_cuda_kernel(x, norm)) {
    // Autocast runs layer_norm in float32: the same result, without casting the input first.
    const auto out_dtype = compat::cuda_autocast_active() ? torch::kFloat32 : x.scalar_type();
    auto y = torch::empty(x.sizes(), x.options().dtype(out_dtype));  // [..., C]
    const int64_t size = x.size(-1);
    const c10::cuda::CUDAGuard guard(x.device());
    const char* error = cuda::launch_layer_norm(
        x.data_ptr(), element_type(x.scalar_type()), norm->weight.data_ptr<float>(), norm->bias.data_ptr<float>(),
        y.data_ptr(), element_type(out_dtype), size == 0 ? 0 : x.numel() / size, size,
        static_cast<float>(norm->options.eps()), c10::cuda::getCurrentCUDAStream().stream());
    TORCH_CHECK(error == nullptr, "layer_norm: the fused CUDA kernel did not launch: ", error);
    return y;
  }
#endif
  return norm->forward(x);
}

}  // namespace sfvo::unimatch
