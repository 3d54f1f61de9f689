#include "sfvo/model/unimatch/instance_norm.h"

#include <torch/csrc/jit/frontend/tracer.h>

#include "sfvo/model/unimatch/norm_operators.h"

namespace sfvo::unimatch {

bool instance_norm_uses_cuda_kernel(const torch::Tensor& x) {
  if (!instance_norm_kernel_takes(x)) return false;
  // The kernel has no backward, and a trace records operators only (an export holds the kernel
  // as the sfvo::instance_norm operator, under a NormOperatorsInTrace).
  if (c10::GradMode::is_enabled() && x.requires_grad()) return false;
  return !torch::jit::tracer::isTracing();
}

torch::Tensor instance_norm(const torch::Tensor& x, bool relu) {
  TORCH_CHECK(x.dim() == 4, "instance_norm: expected [B, C, H, W], got ", x.sizes());
  if (torch::jit::tracer::isTracing() && norm_operators_in_trace()) return instance_norm_operator(x, relu);
  if (instance_norm_uses_cuda_kernel(x)) return fused_instance_norm(x, relu);
  return libtorch_instance_norm(x, relu);
}

}  // namespace sfvo::unimatch
