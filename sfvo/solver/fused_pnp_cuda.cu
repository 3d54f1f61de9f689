#include "sfvo/solver/fused_pnp_cuda.h"

namespace sfvo::fused {
namespace {

constexpr int kThreads = 256;
constexpr int kWarps = kThreads / 32;
constexpr int kMaxBlocksPerProblem = 32;
constexpr int kSamplesPerThread = 1;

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

// This block's part of one direction's translation constants: correspondences first, first +
// stride, ... of `problem`, summed into out[kConstants] (shared memory).
template <typename T>
__device__ void sum_constants(const DirectionView<T>& d, bool forward, int64_t problem, int64_t first, int64_t stride,
                              double* scratch, double* out) {
  double acc[kConstants];
#pragma unroll
  for (int j = 0; j < kConstants; ++j) acc[j] = 0;
  Sample s;
  for (int64_t i = first; i < d.n; i += stride)
    if (load_sample(d, problem, i, s)) add_constants(s, forward, acc);
  block_sum(acc, scratch, out);
}

// This block's part of the Wahba matrix H for the iterate R, t, over both directions, into out[9].
template <typename T>
__device__ void sum_rotation_terms(const ProblemView<T>& v, int64_t problem, int64_t first, int64_t stride,
                                   const double (&R)[9], const double (&t)[3], double* scratch, double* out) {
  double H[9];
#pragma unroll
  for (int i = 0; i < 9; ++i) H[i] = 0;
  const DirectionView<T>* directions[2] = {&v.forward, &v.backward};
  for (int d = 0; d < 2; ++d) {
    Sample s;
    for (int64_t i = first; i < directions[d]->n; i += stride)
      if (load_sample(*directions[d], problem, i, s)) add_rotation_term(s, d == 0, R, t, H);
  }
  block_sum(H, scratch, out);
}

// One block per problem, the whole solve in one launch (small problems, where K launches would
// cost more than the sums).
template <typename T>
__global__ void __launch_bounds__(kThreads) solve_kernel(ProblemView<T> v) {
  const int64_t problem = blockIdx.x;
  __shared__ double scratch[kWarps * kConstants];
  __shared__ double constants[2][kConstants];
  __shared__ double H_sum[9];
  __shared__ double R_shared[9], t_shared[3];
  __shared__ ProblemState state;
  sum_constants(v.forward, true, problem, threadIdx.x, kThreads, scratch, constants[0]);
  sum_constants(v.backward, false, problem, threadIdx.x, kThreads, scratch, constants[1]);
  if (threadIdx.x == 0) {
    start_problem(v, problem, state);
    for (int i = 0; i < 9; ++i) R_shared[i] = state.R[i];
    for (int i = 0; i < 3; ++i) t_shared[i] = state.t[i];
  }
  __syncthreads();

  for (int k = 0; k < v.settings.iterations; ++k) {
    double R[9], t[3];
#pragma unroll
    for (int i = 0; i < 9; ++i) R[i] = R_shared[i];
#pragma unroll
    for (int i = 0; i < 3; ++i) t[i] = t_shared[i];
    sum_rotation_terms(v, problem, threadIdx.x, kThreads, R, t, scratch, H_sum);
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

// Several blocks per problem. The scratch of one launch, in global memory.
struct Workspace {
  unsigned* arrivals;     // [B], blocks of the current launch that have written their sums
  ProblemState* states;   // [B]
  double* constants;      // [B, 2, kConstants]
  double* partials;       // [B, blocks, 2 * kConstants], one block's sums
};

constexpr std::size_t round_up(std::size_t bytes) { return (bytes + 255) / 256 * 256; }

Workspace workspace_at(void* base, int64_t batch, int blocks) {
  auto* bytes = static_cast<char*>(base);
  Workspace w;
  w.arrivals = reinterpret_cast<unsigned*>(bytes);
  bytes += round_up(sizeof(unsigned) * batch);
  w.states = reinterpret_cast<ProblemState*>(bytes);
  bytes += round_up(sizeof(ProblemState) * batch);
  w.constants = reinterpret_cast<double*>(bytes);
  bytes += round_up(sizeof(double) * batch * 2 * kConstants);
  w.partials = reinterpret_cast<double*>(bytes);
  return w;
}

// After every thread of the block has written its part of the block's sums: whether this block is
// the problem's last to do so. That block then reads every block's sums; it also resets the
// counter for the next launch. (The pattern of CUDA's threadFenceReduction sample.)
__device__ bool last_to_arrive(unsigned* arrivals, unsigned blocks) {
  __shared__ bool last;
  __threadfence();  // this thread's writes are visible to the whole device before the count
  __syncthreads();
  if (threadIdx.x == 0) {
    last = atomicAdd(arrivals, 1u) + 1 == blocks;
    if (last) *arrivals = 0;
  }
  __syncthreads();
  return last;
}

// Sums `count` values of every block of `problem` in block order (the same on every run).
__device__ void sum_partials(const double* partials, int64_t problem, int blocks, int count, double* out) {
  for (int j = threadIdx.x; j < count; j += kThreads) {
    double sum = 0;
    for (int g = 0; g < blocks; ++g) sum += __ldcg(partials + (problem * blocks + g) * (2 * kConstants) + j);
    out[j] = sum;
  }
  __syncthreads();
}

template <typename T>
__device__ void finish_solve_if_done(const ProblemView<T>& v, const Workspace& w, int64_t problem, int iteration,
                                     ProblemState& state) {
  if (iteration + 1 < v.settings.iterations) return;
  const double* constants = w.constants + problem * 2 * kConstants;
  write_solution(v, problem, constants[40] + constants[kConstants + 40], state);
}

template <typename T>
__global__ void __launch_bounds__(kThreads) constants_kernel(ProblemView<T> v, Workspace w, int blocks) {
  const int64_t problem = blockIdx.y;
  const int64_t stride = static_cast<int64_t>(blocks) * kThreads;
  __shared__ double scratch[kWarps * kConstants];
  __shared__ double sums[2 * kConstants];
  const int64_t first = blockIdx.x * kThreads + threadIdx.x;
  sum_constants(v.forward, true, problem, first, stride, scratch, sums);
  sum_constants(v.backward, false, problem, first, stride, scratch, sums + kConstants);
  for (int j = threadIdx.x; j < 2 * kConstants; j += kThreads)
    w.partials[(problem * blocks + blockIdx.x) * (2 * kConstants) + j] = sums[j];
  if (!last_to_arrive(w.arrivals + problem, blocks)) return;
  sum_partials(w.partials, problem, blocks, 2 * kConstants, w.constants + problem * 2 * kConstants);
  if (threadIdx.x == 0) {
    ProblemState state;
    start_problem(v, problem, state);
    w.states[problem] = state;
    finish_solve_if_done(v, w, problem, -1, state);  // K = 0: the warm start is the answer
  }
}

template <typename T>
__global__ void __launch_bounds__(kThreads) iteration_kernel(ProblemView<T> v, Workspace w, int blocks, int k) {
  const int64_t problem = blockIdx.y;
  const int64_t stride = static_cast<int64_t>(blocks) * kThreads;
  __shared__ double scratch[kWarps * 9];
  __shared__ double H_sum[9];
  double R[9], t[3];
  const ProblemState& current = w.states[problem];  // written by the previous launch
#pragma unroll
  for (int i = 0; i < 9; ++i) R[i] = current.R[i];
#pragma unroll
  for (int i = 0; i < 3; ++i) t[i] = current.t[i];
  sum_rotation_terms(v, problem, blockIdx.x * kThreads + threadIdx.x, stride, R, t, scratch, H_sum);
  if (threadIdx.x < 9) w.partials[(problem * blocks + blockIdx.x) * (2 * kConstants) + threadIdx.x] = H_sum[threadIdx.x];
  if (!last_to_arrive(w.arrivals + problem, blocks)) return;
  sum_partials(w.partials, problem, blocks, 9, H_sum);
  if (threadIdx.x == 0) {
    ProblemState state = w.states[problem];
    const double* constants = w.constants + problem * 2 * kConstants;
    finish_iteration(H_sum, v.forward.n > 0 ? constants : nullptr, v.backward.n > 0 ? constants + kConstants : nullptr,
                     v.settings, k + 1 == v.settings.iterations, state);
    w.states[problem] = state;
    finish_solve_if_done(v, w, problem, k, state);
  }
}

const char* last_error() {
  const cudaError_t status = cudaGetLastError();
  return status == cudaSuccess ? nullptr : cudaGetErrorString(status);
}

template <typename T>
const char* launch(const ProblemView<T>& problems, int blocks, void* workspace, cudaStream_t stream) {
  if (problems.batch <= 0) return nullptr;
  if (blocks <= 1) {
    solve_kernel<T><<<static_cast<unsigned>(problems.batch), kThreads, 0, stream>>>(problems);
    return last_error();
  }
  if (problems.batch > 65535) return "the fused solver spreads at most 65535 problems over several blocks";
  if (workspace == nullptr) return "the fused solver's multi-block launch needs its workspace";
  const Workspace w = workspace_at(workspace, problems.batch, blocks);
  const dim3 grid(static_cast<unsigned>(blocks), static_cast<unsigned>(problems.batch));
  constants_kernel<T><<<grid, kThreads, 0, stream>>>(problems, w, blocks);
  if (const char* error = last_error()) return error;
  for (int k = 0; k < problems.settings.iterations; ++k) {
    iteration_kernel<T><<<grid, kThreads, 0, stream>>>(problems, w, blocks, k);
    if (const char* error = last_error()) return error;
  }
  return nullptr;
}

}  // namespace

int blocks_per_problem(int64_t correspondences) {
  const int64_t per_block = static_cast<int64_t>(kThreads) * kSamplesPerThread;
  const int64_t blocks = (correspondences + per_block - 1) / per_block;
  return static_cast<int>(blocks < 1 ? 1 : (blocks > kMaxBlocksPerProblem ? kMaxBlocksPerProblem : blocks));
}

std::size_t workspace_bytes(int64_t batch, int blocks) {
  if (blocks <= 1 || batch <= 0) return 0;
  return round_up(sizeof(unsigned) * batch) + round_up(sizeof(ProblemState) * batch) +
         round_up(sizeof(double) * batch * 2 * kConstants) +
         sizeof(double) * static_cast<std::size_t>(batch) * blocks * 2 * kConstants;
}

const char* launch_on_cuda(const ProblemView<float>& problems, int blocks, void* workspace, cudaStream_t stream) {
  return launch(problems, blocks, workspace, stream);
}
const char* launch_on_cuda(const ProblemView<double>& problems, int blocks, void* workspace, cudaStream_t stream) {
  return launch(problems, blocks, workspace, stream);
}

}  // namespace sfvo::fused
