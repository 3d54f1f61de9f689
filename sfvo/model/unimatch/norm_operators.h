#pragma once

#include <torch/torch.h>

namespace sfvo::unimatch {

/// The fused instance-norm and layer-norm kernels as TorchScript operators, so that an export can
/// record them (a trace records operators, not the C++ that launches kernels):
///   sfvo::instance_norm(Tensor x, bool relu) -> Tensor
///   sfvo::layer_norm(Tensor x, Tensor weight, Tensor bias, float eps, bool float_output) -> Tensor
/// On CUDA each runs its kernel where the kernel applies (else, and on the CPU, LibTorch's layers),
/// so a model that holds them runs anywhere this library is linked, but not in a LibTorch or
/// Python process without it. float_output: the result in float32 whatever x's dtype (what
/// autocast makes of layer_norm).

/// Registers the operators with the dispatcher. Static registration does it at start-up; calling
/// this from the code that loads TorchScript keeps a static link from dropping it. Idempotent.
void register_norm_operators();

/// The operators through the dispatcher (so a trace records them).
torch::Tensor instance_norm_operator(const torch::Tensor& x, bool relu);
torch::Tensor layer_norm_operator(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                                  double eps, bool float_output);

/// While one is alive on this thread, instance_norm() and layer_norm() under a TorchScript trace
/// call the operators above instead of LibTorch's layers (deploy::ExportOptions::norm_kernels).
class NormOperatorsInTrace {
 public:
  NormOperatorsInTrace();
  ~NormOperatorsInTrace();
  NormOperatorsInTrace(const NormOperatorsInTrace&) = delete;
  NormOperatorsInTrace& operator=(const NormOperatorsInTrace&) = delete;

 private:
  bool previous_;
};

/// Whether a NormOperatorsInTrace is alive on this thread.
bool norm_operators_in_trace();

/// Whether this build has the fused CUDA kernels (SFVO_CUDA_KERNELS and a CUDA LibTorch).
bool norm_kernels_built();

/// The kernels' own conditions on their inputs (device, dtype, layout, sizes), without the
/// inference-only ones of instance_norm_uses_cuda_kernel and layer_norm_uses_cuda_kernel.
bool instance_norm_kernel_takes(const torch::Tensor& x);
bool layer_norm_kernel_takes(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias);

/// nn.InstanceNorm2d's defaults (eps 1e-5, no affine terms), then ReLU where `relu`: LibTorch's
/// layers, where the kernel does not run.
torch::Tensor libtorch_instance_norm(const torch::Tensor& x, bool relu);

/// The kernels themselves; callers check *_kernel_takes first (they throw c10::Error otherwise,
/// and on a build without them).
torch::Tensor fused_instance_norm(const torch::Tensor& x, bool relu);
torch::Tensor fused_layer_norm(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                               double eps, bool float_output);

}  // namespace sfvo::unimatch
