#include "sfvo/model/unimatch/norm_operators.h"

#include <ATen/core/dispatch/Dispatcher.h>
#include <torch/library.h>

#include "sfvo/core/environment.h"

#ifdef SFVO_WITH_CUDA_KERNELS
#include <c10/cuda/CUDAGuard.h>
#include <c10/cuda/CUDAStream.h>

#include "sfvo/model/unimatch/instance_norm_cuda.h"
#include "sfvo/model/unimatch/layer_norm_cuda.h"
#endif

namespace sfvo::unimatch {
namespace {

constexpr double kInstanceNormEps = 1e-5;

thread_local bool t_operators_in_trace = false;

// SFVO_PLAIN_INSTANCE_NORM=1 / SFVO_PLAIN_LAYER_NORM=1 keep LibTorch's kernels, so that a
// benchmark can time both in one run (an export that holds the operators included).
bool plain_instance_norm_requested() {
  static const bool plain = environment_flag("SFVO_PLAIN_INSTANCE_NORM");
  return plain;
}

bool plain_layer_norm_requested() {
  static const bool plain = environment_flag("SFVO_PLAIN_LAYER_NORM");
  return plain;
}

bool is_kernel_dtype(torch::ScalarType dtype) {
  return dtype == torch::kFloat32 || dtype == torch::kFloat16 || dtype == torch::kBFloat16;
}

#ifdef SFVO_WITH_CUDA_KERNELS
cuda::ElementType element_type(torch::ScalarType dtype) {
  return dtype == torch::kFloat32   ? cuda::ElementType::kFloat32
         : dtype == torch::kFloat16 ? cuda::ElementType::kFloat16
                                    : cuda::ElementType::kBFloat16;
}
#endif

torch::Tensor libtorch_layer_norm(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                                  double eps, bool float_output) {
  return torch::layer_norm(float_output ? x.to(torch::kFloat32) : x, {x.size(-1)}, weight, bias, eps);
}

// The operators' kernels: these never call instance_norm() or layer_norm(), which under a trace
// would call the operator again.
torch::Tensor instance_norm_kernel(const torch::Tensor& x, bool relu) {
  TORCH_CHECK(x.dim() == 4, "sfvo::instance_norm: expected x [B, C, H, W], got ", x.sizes());
  return instance_norm_kernel_takes(x) ? fused_instance_norm(x, relu) : libtorch_instance_norm(x, relu);
}

torch::Tensor layer_norm_kernel(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                                double eps, bool float_output) {
  TORCH_CHECK(x.dim() >= 1 && weight.dim() == 1 && bias.dim() == 1 && weight.size(0) == x.size(-1) &&
                  bias.size(0) == x.size(-1),
              "sfvo::layer_norm: expected x [..., C] with weight and bias [C], got ", x.sizes(), ", ", weight.sizes(),
              " and ", bias.sizes());
  return layer_norm_kernel_takes(x, weight, bias) ? fused_layer_norm(x, weight, bias, eps, float_output)
                                                  : libtorch_layer_norm(x, weight, bias, eps, float_output);
}

}  // namespace

torch::Tensor libtorch_instance_norm(const torch::Tensor& x, bool relu) {
  auto y = torch::nn::functional::instance_norm(x, torch::nn::functional::InstanceNormFuncOptions().eps(kInstanceNormEps));
  return relu ? y.relu_() : y;
}

TORCH_LIBRARY(sfvo, m) {
  m.def("instance_norm(Tensor x, bool relu) -> Tensor");
  m.def("layer_norm(Tensor x, Tensor weight, Tensor bias, float eps, bool float_output) -> Tensor");
}

// One implementation for every backend: on CUDA it takes the kernel where that applies.
TORCH_LIBRARY_IMPL(sfvo, CompositeExplicitAutograd, m) {
  m.impl("instance_norm", &instance_norm_kernel);
  m.impl("layer_norm", &layer_norm_kernel);
}

void register_norm_operators() {
  // The registrations above are static objects of this translation unit; a call into it is what
  // keeps a static link from leaving them out.
  static const bool found = c10::Dispatcher::singleton().findSchema({"sfvo::instance_norm", ""}).has_value();
  TORCH_CHECK(found, "sfvo::instance_norm is not registered");
}

torch::Tensor instance_norm_operator(const torch::Tensor& x, bool relu) {
  static const auto op = c10::Dispatcher::singleton()
                             .findSchemaOrThrow("sfvo::instance_norm", "")
                             .typed<torch::Tensor(const torch::Tensor&, bool)>();
  return op.call(x, relu);
}

torch::Tensor layer_norm_operator(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                                  double eps, bool float_output) {
  static const auto op =
      c10::Dispatcher::singleton()
          .findSchemaOrThrow("sfvo::layer_norm", "")
          .typed<torch::Tensor(const torch::Tensor&, const torch::Tensor&, const torch::Tensor&, double, bool)>();
  return op.call(x, weight, bias, eps, float_output);
}

NormOperatorsInTrace::NormOperatorsInTrace() : previous_(t_operators_in_trace) { t_operators_in_trace = true; }
NormOperatorsInTrace::~NormOperatorsInTrace() { t_operators_in_trace = previous_; }

bool norm_operators_in_trace() { return t_operators_in_trace; }

bool norm_kernels_built() {
#ifdef SFVO_WITH_CUDA_KERNELS
  return true;
#else
  return false;
#endif
}

bool instance_norm_kernel_takes(const torch::Tensor& x) {
  if (!norm_kernels_built() || plain_instance_norm_requested()) return false;
  return x.defined() && x.is_cuda() && x.dim() == 4 && x.is_contiguous() && is_kernel_dtype(x.scalar_type());
}

bool layer_norm_kernel_takes(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias) {
  if (!norm_kernels_built() || plain_layer_norm_requested()) return false;
  if (!x.defined() || !x.is_cuda() || x.dim() < 1 || !x.is_contiguous() || !is_kernel_dtype(x.scalar_type())) return false;
  if (x.size(-1) > 1024) return false;
  for (const auto* p : {&weight, &bias}) {
    if (!p->defined() || p->dim() != 1 || p->size(0) != x.size(-1) || p->scalar_type() != torch::kFloat32 ||
        p->device() != x.device() || !p->is_contiguous()) {
      return false;
    }
  }
  return true;
}

torch::Tensor fused_instance_norm(const torch::Tensor& x, bool relu) {
#ifdef SFVO_WITH_CUDA_KERNELS
  auto y = torch::empty_like(x);  // [B, C, H, W]
  const c10::cuda::CUDAGuard guard(x.device());
  const char* error = cuda::launch_instance_norm(x.data_ptr(), y.data_ptr(), element_type(x.scalar_type()),
                                                 x.size(0) * x.size(1), x.size(2) * x.size(3),
                                                 static_cast<float>(kInstanceNormEps), relu,
                                                 c10::cuda::getCurrentCUDAStream().stream());
  TORCH_CHECK(error == nullptr, "instance_norm: the fused CUDA kernel did not launch: ", error);
  return y;
#else
  (void)relu;
  TORCH_CHECK(false, "instance_norm: this build has no fused CUDA kernel (asked for ", x.sizes(), ")");
#endif
}

torch::Tensor fused_layer_norm(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                               double eps, bool float_output) {
#ifdef SFVO_WITH_CUDA_KERNELS
  const auto out_dtype = float_output ? torch::kFloat32 : x.scalar_type();
  auto y = torch::empty(x.sizes(), x.options().dtype(out_dtype));  // [..., C]
  const int64_t size = x.size(-1);
  const c10::cuda::CUDAGuard guard(x.device());
  const char* error = cuda::launch_layer_norm(x.data_ptr(), element_type(x.scalar_type()), weight.data_ptr<float>(),
                                              bias.data_ptr<float>(), y.data_ptr(), element_type(out_dtype),
                                              size == 0 ? 0 : x.numel() / size, size, static_cast<float>(eps),
                                              c10::cuda::getCurrentCUDAStream().stream());
  TORCH_CHECK(error == nullptr, "layer_norm: the fused CUDA kernel did not launch: ", error);
  return y;
#else
  (void)weight;
  (void)bias;
  (void)eps;
  (void)float_output;
  TORCH_CHECK(false, "layer_norm: this build has no fused CUDA kernel (asked for ", x.sizes(), ")");
#endif
}

}  // namespace sfvo::unimatch
