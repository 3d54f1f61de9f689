#pragma once

#include <torch/torch.h>

#include "sfvo/solver/pnp.h"

namespace sfvo {

/// True when this build carries the fused solver's CUDA kernel (a CUDA LibTorch and nvcc).
bool fused_solver_has_cuda_kernel();

/// Thread blocks the CUDA kernel gives one problem of `correspondences` per direction (1 without
/// the kernel). With one, the whole solve is one launch; with more, K + 1 launches whose blocks
/// share the sums. SFVO_FUSED_PNP_BLOCKS=n in the environment fixes it (for benchmarks).
int fused_solver_cuda_blocks(int64_t correspondences);

/// Whether solve_fused can take this problem: decoupled weights, float32 or float64, on the CPU
/// or (with the kernel) CUDA, no input that needs a gradient while grad mode is on, and no
/// TorchScript trace being recorded (an exported model keeps the tensor path).
bool fused_solver_applies(const PnpProblem& problem, const torch::Tensor& R_init, const torch::Tensor& t_init);

/// PnpSolver's decoupled solve without autograd: on CUDA one kernel launch for all K iterations
/// (a thread block per problem, float64 sums, nothing synchronises with the host, so a CUDA graph
/// can capture it), on the CPU the same arithmetic as a loop per problem. The caller (PnpSolver)
/// has checked shapes, dtypes and devices. Invalid problems return the warm start, as PnpSolver.
PnpSolution solve_fused(const PnpProblem& problem, const torch::Tensor& R_init, const torch::Tensor& t_init,
                        const PnpOptions& options);

}  // namespace sfvo
