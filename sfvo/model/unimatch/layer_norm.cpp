#include "sfvo/model/unimatch/layer_norm.h"

#include <torch/csrc/jit/frontend/tracer.h>

#include "sfvo/core/torch_compat.h"
#include "sfvo/model/unimatch/norm_operators.h"

namespace sfvo::unimatch {
namespace {

bool needs_gradient(const torch::Tensor& t) { return t.defined() && t.requires_grad(); }

// The module's layer norm is the operator's: one axis, with affine terms.
bool is_affine_over_last_axis(const torch::Tensor& x, torch::nn::LayerNorm& norm) {
  const auto& shape = norm->options.normalized_shape();
  return x.defined() && x.dim() >= 1 && shape.size() == 1 && shape[0] == x.size(-1) &&
         norm->options.elementwise_affine() && norm->weight.defined() && norm->bias.defined();
}

}  // namespace

bool layer_norm_uses_cuda_kernel(const torch::Tensor& x, torch::nn::LayerNorm& norm) {
  if (!is_affine_over_last_axis(x, norm) || !layer_norm_kernel_takes(x, norm->weight, norm->bias)) return false;
  if (c10::GradMode::is_enabled() && (needs_gradient(x) || needs_gradient(norm->weight) || needs_gradient(norm->bias))) {
    return false;
  }
  return !torch::jit::tracer::isTracing();
}

torch::Tensor layer_norm(const torch::Tensor& x, torch::nn::LayerNorm& norm) {
  // Autocast runs layer_norm in float32: the same result, without casting the input first.
  const bool float_output = compat::cuda_autocast_active();
  if (torch::jit::tracer::isTracing() && norm_operators_in_trace() && is_affine_over_last_axis(x, norm)) {
    return layer_norm_operator(x, norm->weight, norm->bias, norm->options.eps(), float_output);
  }
  if (layer_norm_uses_cuda_kernel(x, norm)) {
    return fused_layer_norm(x, norm->weight, norm->bias, norm->options.eps(), float_output);
  }
  return norm->forward(x);
}

}  // namespace sfvo::unimatch
