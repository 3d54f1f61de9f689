#include "sfvo/solver/fused_pnp_cuda.h"

namespace sfvo::fused {
namespace {

constexpr int kThreads = 256;
constexpr int kWarps = kThreads / 32;

// Sums each thread's `count` values over the block into out[count] (shared memory). The order of
// the additions is fixed, so the result is the same on every run.
template <int count>
__device__ void block_sum(const double (&values)[count], double* scratch /* [kWarps * count] */, double* out) {
  const int lane = threadIdx.x & 31, warp = threadIdx.x >> 5;
#pragma unroll
  for (int j = 0; j < count; ++j) {
    double v = values[j];
#pragma unroll
    for (int offset = 16; offset > 0; offset >>= 1) v += __shfl_down_sync(0xffffffffu, v, offset);
    if (lane == 0) scratch[warp * count + j] = v;
  }
  __syncthreads();
  for (int j = threadIdx.x; j < count; j += kThreads) {
    double sum = 0;
    for (int w = 0; w < kWarps; ++w) sum += scratch[w * count + j];
    out[j] = sum;
  }
  __syncthreads();
}

template <typename T>
__global__ void __launch_bounds__(kThreads) solve_kernel(ProblemView<T> v) {
  const int64_t problem = blockIdx.x;
  __shared__ double scratch[kWarps * kConstants];
  __shared__ double constants[2][kConstants];
  __shared__ double H_sum[9];
  __shared__ double R_shared[9], t_shared[3];
  __shared__ ProblemState state;
  const DirectionView<T>* directions[2] = {&v.forward, &v.backward};

  for (int d = 0; d < 2; ++d) {
    double acc[kConstants];
#pragma unroll
    for (int j = 0; j < kConstants; ++j) acc[j] = 0;
    Sample s;
    for (int64_t i = threadIdx.x; i < directions[d]->n; i += kThreads)
      if (load_sample(*directions[d], problem, i, s)) add_constants(s, d == 0, acc);
    block_sum(acc, scratch, constants[d]);
  }
  if (threadIdx.x == 0) {
    start_problem(v, problem, state);
    for (int i = 0; i < 9; ++i) R_shared[i] = state.R[i];
    for (int i = 0; i < 3; ++i) t_shared[i] = state.t[i];
  }
  __syncthreads();

  for (int k = 0; k < v.settings.iterations; ++k) {
    double R[9], t[3], H[9];
#pragma unroll
    for (int i = 0; i < 9; ++i) {
      R[i] = R_shared[i];
      H[i] = 0;
    }
#pragma unroll
    for (int i = 0; i < 3; ++i) t[i] = t_shared[i];
    for (int d = 0; d < 2; ++d) {
      Sample s;
      for (int64_t i = threadIdx.x; i < directions[d]->n; i += kThreads)
        if (load_sample(*directions[d], problem, i, s)) add_rotation_term(s, d == 0, R, t, H);
    }
    block_sum(H, scratch, H_sum);
    if (threadIdx.x == 0) {
      finish_iteration(H_sum, v.forward.n > 0 ? constants[0] : nullptr, v.backward.n > 0 ? constants[1] : nullptr,
                       v.settings, k + 1 == v.settings.iterations, state);
      for (int i = 0; i < 9; ++i) R_shared[i] = state.R[i];
      for (int i = 0; i < 3; ++i) t_shared[i] = state.t[i];
    }
    __syncthreads();
  }
  if (threadIdx.x == 0) write_solution(v, problem, constants[0][40] + constants[1][40], state);
}

template <typename T>
const char* launch(const ProblemView<T>& problems, cudaStream_t stream) {
  if (problems.batch <= 0) return nullptr;
  solve_kernel<T><<<static_cast<unsigned>(problems.batch), kThreads, 0, stream>>>(problems);
  const cudaError_t status = cudaGetLastError();
  return status == cudaSuccess ? nullptr : cudaGetErrorString(status);
}

}  // namespace

const char* launch_on_cuda(const ProblemView<float>& problems, cudaStream_t stream) { return launch(problems, stream); }
const char* launch_on_cuda(const ProblemView<double>& problems, cudaStream_t stream) { return launch(problems, stream); }

}  // namespace sfvo::fused
