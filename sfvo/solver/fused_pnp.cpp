#include "sfvo/solver/fused_pnp.h"

#include <algorithm>

#include <ATen/Parallel.h>
#include <torch/csrc/jit/frontend/tracer.h>

#include "sfvo/core/environment.h"
#include "sfvo/solver/fused_pnp_core.h"

#ifdef SFVO_WITH_CUDA_KERNELS
#include <c10/cuda/CUDAGuard.h>
#include <c10/cuda/CUDAStream.h>

#include "sfvo/solver/fused_pnp_cuda.h"
#endif

namespace sfvo {
namespace {

bool needs_gradient(const torch::Tensor& t) { return t.defined() && t.requires_grad(); }

bool needs_gradient(const Correspondences& c) {
  return needs_gradient(c.points) || needs_gradient(c.bearings) || needs_gradient(c.rotation_weights) ||
         needs_gradient(c.translation_weights);
}

// Contiguous copies (where needed) live in `keep` for as long as the raw pointers are used.
template <typename T>
fused::DirectionView<T> view_of(const Correspondences& c, std::vector<torch::Tensor>& keep) {
  fused::DirectionView<T> view;
  if (!c.defined()) return view;
  auto data = [&](const torch::Tensor& t) {
    keep.push_back(t.contiguous());
    return keep.back().data_ptr<T>();
  };
  view.points = data(c.points);
  view.bearings = data(c.bearings);
  view.rotation_weights = data(c.rotation_weights);
  view.translation_weights = data(c.translation_weights);
  if (c.mask.defined()) {
    keep.push_back(c.mask.contiguous());
    view.mask = keep.back().data_ptr<bool>();
  }
  view.n = c.points.size(1);
  return view;
}

template <typename T>
PnpSolution solve_typed(const PnpProblem& problem, const torch::Tensor& R_init, const torch::Tensor& t_init,
                        const PnpOptions& options) {
  const auto& first = problem.forward.defined() ? problem.forward : problem.backward;
  const int64_t B = first.points.size(0);
  const auto tensor_options = first.points.options();
  std::vector<torch::Tensor> keep;
  fused::ProblemView<T> view;
  view.forward = view_of<T>(problem.forward, keep);
  view.backward = view_of<T>(problem.backward, keep);
  if (R_init.defined()) {
    keep.push_back(R_init.contiguous());
    view.R_init = keep.back().data_ptr<T>();
  }
  if (t_init.defined()) {
    keep.push_back(t_init.contiguous());
    view.t_init = keep.back().data_ptr<T>();
  }
  PnpSolution solution;
  solution.R_next_cur = torch::empty({B, 3, 3}, tensor_options);  // [B, 3, 3]
  solution.t_next_cur = torch::empty({B, 3}, tensor_options);     // [B, 3]
  solution.valid = torch::empty({B}, tensor_options.dtype(torch::kBool));
  view.R_out = solution.R_next_cur.data_ptr<T>();
  view.t_out = solution.t_next_cur.data_ptr<T>();
  view.valid_out = solution.valid.data_ptr<bool>();
  view.batch = B;
  view.settings.iterations = options.iterations;
  view.settings.min_correspondences = options.min_correspondences;
  view.settings.relative_damping = options.relative_damping;
  view.settings.rank_tolerance = options.rank_tolerance;
  view.settings.condition_tolerance = options.condition_tolerance;

  if (first.points.is_cuda()) {
#ifdef SFVO_WITH_CUDA_KERNELS
    const c10::cuda::CUDAGuard guard(first.points.device());
    const int blocks = fused_solver_cuda_blocks(std::max(view.forward.n, view.backward.n));
    const auto workspace = torch::zeros({static_cast<int64_t>(fused::workspace_bytes(B, blocks))},
                                        tensor_options.dtype(torch::kUInt8));  // the kernels' sums and iterates
    const char* error = fused::launch_on_cuda(view, blocks, workspace.numel() > 0 ? workspace.data_ptr() : nullptr,
                                              c10::cuda::getCurrentCUDAStream().stream());
    TORCH_CHECK(error == nullptr, "PnpSolver: the fused CUDA kernel did not launch: ", error);
#else
    TORCH_CHECK(false, "PnpSolver: this build has no fused CUDA kernel (fused_solver_has_cuda_kernel() is false)");
#endif
  } else {
    at::parallel_for(0, B, 1, [&](int64_t begin, int64_t end) {
      for (int64_t b = begin; b < end; ++b) fused::solve_problem_on_host(view, b);
    });
  }
  return solution;
}

}  // namespace

bool fused_solver_has_cuda_kernel() {
#ifdef SFVO_WITH_CUDA_KERNELS
  return true;
#else
  return false;
#endif
}

int fused_solver_cuda_blocks(int64_t correspondences) {
#ifdef SFVO_WITH_CUDA_KERNELS
  // A fixed count lets a benchmark compare the layouts in one run.
  static const auto requested = environment_integer("SFVO_FUSED_PNP_BLOCKS", 1, 32);
  return requested ? static_cast<int>(*requested) : fused::blocks_per_problem(correspondences);
#else
  (void)correspondences;
  return 1;
#endif
}

bool fused_solver_applies(const PnpProblem& problem, const torch::Tensor& R_init, const torch::Tensor& t_init) {
  const auto& first = problem.forward.defined() ? problem.forward : problem.backward;
  if (!first.points.defined()) return false;
  // A trace records tensor ops only: the fused solve's raw-pointer writes would leave the traced
  // model returning uninitialised memory (sfvo_export traces the whole network, solver included).
  if (torch::jit::tracer::isTracing()) return false;
  const auto dtype = first.points.scalar_type();
  if (dtype != torch::kFloat32 && dtype != torch::kFloat64) return false;
  const auto device = first.points.device();
  if (!(device.is_cpu() || (device.is_cuda() && fused_solver_has_cuda_kernel()))) return false;
  if (c10::GradMode::is_enabled() && (needs_gradient(problem.forward) || needs_gradient(problem.backward) ||
                                        needs_gradient(R_init) || needs_gradient(t_init))) {
    return false;
  }
  for (const auto* c : {&problem.forward, &problem.backward})
    if (c->defined() && !c->translation_weights.defined()) return false;  // coupled weights
  return true;
}

PnpSolution solve_fused(const PnpProblem& problem, const torch::Tensor& R_init, const torch::Tensor& t_init,
                        const PnpOptions& options) {
  const auto& first = problem.forward.defined() ? problem.forward : problem.backward;
  TORCH_CHECK(first.points.defined(), "PnpSolver: expected forward or backward correspondences, got neither");
  if (first.points.scalar_type() == torch::kFloat64) return solve_typed<double>(problem, R_init, t_init, options);
  TORCH_CHECK(first.points.scalar_type() == torch::kFloat32, "PnpSolver: the fused solve expected float32 or float64, got ",
              first.points.scalar_type());
  return solve_typed<float>(problem, R_init, t_init, options);
}

}  // namespace sfvo
