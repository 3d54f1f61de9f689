#include "sfvo/model/unimatch/layer_norm_cuda.h"

namespace sfvo::unimatch::cuda {
namespace {

constexpr int kThreads = 256;
constexpr int kRowsPerBlock = kThreads / 32;

__device__ inline float warp_sum(float v) {
  for (int offset = 16; offset > 0; offset >>= 1) v += __shfl_xor_sync(0xffffffffu, v, offset);
  return v;
}

// One warp per row, the row in registers: the mean, then the variance about it (two passes over
// registers, not memory). Lane l holds elements l, l + 32, ...: each load is 32 consecutive ones.
template <typename In, typename Out, int kPerLane>
__global__ void __launch_bounds__(kThreads)
    layer_norm_kernel(const In* x, const float* weight, const float* bias, Out* y, int64_t rows, int size, float eps) {
  const int lane = threadIdx.x & 31;
  const int64_t row = static_cast<int64_t>(blockIdx.x) * kRowsPerBlock + (threadIdx.x >> 5);
  if (row >= rows) return;  // the whole warp: a row belongs to one warp
  const In* in = x + row * size;
  float v[kPerLane];
  float sum = 0.f;
#pragma unroll
  for (int j = 0; j < kPerLane; ++j) {
    const int i = lane + 32 * j;
    v[j] = i < size ? to_float(in[i]) : 0.f;
    sum += v[j];
  }
  const float mean = warp_sum(sum) / static_cast<float>(size);
  float squares = 0.f;
#pragma unroll
  for (int j = 0; j < kPerLane; ++j) {
    const float d = lane + 32 * j < size ? v[j] - mean : 0.f;
    squares += d * d;
  }
  const float inverse_std = rsqrtf(warp_sum(squares) / static_cast<float>(size) + eps);
  Out* out = y + row * size;
#pragma unroll
  for (int j = 0; j < kPerLane; ++j) {
    const int i = lane + 32 * j;
    if (i < size) out[i] = from_float<Out>((v[j] - mean) * inverse_std * weight[i] + bias[i]);
  }
}

template <typename In, typename Out>
const char* launch_typed(const void* x, const float* weight, const float* bias, void* y, int64_t rows, int size,
                         float eps, cudaStream_t stream) {
  const int64_t blocks = (rows + kRowsPerBlock - 1) / kRowsPerBlock;
  if (blocks > 2147483647LL) return "layer norm: more rows than a grid holds";
  const auto* in = static_cast<const In*>(x);
  auto* out = static_cast<Out*>(y);
  const auto grid = static_cast<unsigned>(blocks);
  if (size <= 128) {
    layer_norm_kernel<In, Out, 4><<<grid, kThreads, 0, stream>>>(in, weight, bias, out, rows, size, eps);
  } else if (size <= 256) {
    layer_norm_kernel<In, Out, 8><<<grid, kThreads, 0, stream>>>(in, weight, bias, out, rows, size, eps);
  } else if (size <= 512) {
    layer_norm_kernel<In, Out, 16><<<grid, kThreads, 0, stream>>>(in, weight, bias, out, rows, size, eps);
  } else {
    layer_norm_kernel<In, Out, 32><<<grid, kThreads, 0, stream>>>(in, weight, bias, out, rows, size, eps);
  }
  const cudaError_t status = cudaGetLastError();
  return status == cudaSuccess ? nullptr : cudaGetErrorString(status);
}

template <typename In>
const char* launch_for_input(const void* x, ElementType out_type, ElementType in_type, const float* weight,
                             const float* bias, void* y, int64_t rows, int size, float eps, cudaStream_t stream) {
  if (out_type == ElementType::kFloat32) return launch_typed<In, float>(x, weight, bias, y, rows, size, eps, stream);
  if (out_type != in_type) return "layer norm: the output is float32 or the input's type";
  return launch_typed<In, In>(x, weight, bias, y, rows, size, eps, stream);
}

}  // namespace

const char* launch_layer_norm(const void* x, ElementType in_type, const float* weight, const float* bias, void* y,
                              ElementType out_type, int64_t rows, int64_t size, float eps, cudaStream_t stream) {
  if (size < 1 || size > 1024) return "layer norm: rows of 1 to 1024 elements only";
  if (rows <= 0) return nullptr;
  const int n = static_cast<int>(size);
  switch (in_type) {
    case ElementType::kFloat32:
      return launch_for_input<float>(x, out_type, in_type, weight, bias, y, rows, n, eps, stream);
    case ElementType::kFloat16:
      return launch_for_input<__half>(x, out_type, in_type, weight, bias, y, rows, n, eps, stream);
    case ElementType::kBFloat16:
      return launch_for_input<__nv_bfloat16>(x, out_type, in_type, weight, bias, y, rows, n, eps, stream);
  }
  return "layer norm: unknown element type";
}

}  // namespace sfvo::unimatch::cuda
