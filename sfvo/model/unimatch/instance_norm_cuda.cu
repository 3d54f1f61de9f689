#include "sfvo/model/unimatch/instance_norm_cuda.h"

namespace sfvo::unimatch::cuda {
namespace {

// 16 bytes of elements, the widest load a thread issues.
template <typename T>
struct alignas(16) Pack {
  static constexpr int kSize = 16 / sizeof(T);
  T v[kSize];
};

// Sums (a, b) over the block; every thread gets the result. Fixed order: the same on every run.
__device__ float2 block_sum(float2 value, float2* scratch /* [32] */) {
  const int lane = threadIdx.x & 31, warp = threadIdx.x >> 5, warps = (blockDim.x + 31) >> 5;
  for (int offset = 16; offset > 0; offset >>= 1) {
    value.x += __shfl_down_sync(0xffffffffu, value.x, offset);
    value.y += __shfl_down_sync(0xffffffffu, value.y, offset);
  }
  if (lane == 0) scratch[warp] = value;
  __syncthreads();
  if (threadIdx.x == 0) {
    float2 total = make_float2(0.f, 0.f);
    for (int w = 0; w < warps; ++w) {
      total.x += scratch[w].x;
      total.y += scratch[w].y;
    }
    scratch[32] = total;
  }
  __syncthreads();
  return scratch[32];
}

// One block per plane: one pass for the statistics, one (from L2) for the output. The sums are
// taken about the plane's first element, so that the variance S2/n - (S1/n)^2 does not lose its
// digits to a large mean (the shifted-data algorithm).
template <typename T, bool vectorized>
__global__ void instance_norm_kernel(const T* x, T* y, int64_t plane_size, float eps, bool relu) {
  __shared__ float2 scratch[33];
  const T* in = x + blockIdx.x * plane_size;
  T* out = y + blockIdx.x * plane_size;
  const float shift = to_float(in[0]);
  float2 sums = make_float2(0.f, 0.f);
  constexpr int kPack = Pack<T>::kSize;
  const int64_t packs = vectorized ? plane_size / kPack : 0;
  if (vectorized) {
    const auto* in_packs = reinterpret_cast<const Pack<T>*>(in);
    for (int64_t i = threadIdx.x; i < packs; i += blockDim.x) {
      const Pack<T> p = in_packs[i];
#pragma unroll
      for (int j = 0; j < kPack; ++j) {
        const float d = to_float(p.v[j]) - shift;
        sums.x += d;
        sums.y += d * d;
      }
    }
  } else {
    for (int64_t i = threadIdx.x; i < plane_size; i += blockDim.x) {
      const float d = to_float(in[i]) - shift;
      sums.x += d;
      sums.y += d * d;
    }
  }
  sums = block_sum(sums, scratch);
  const float n = static_cast<float>(plane_size);
  const float mean_offset = sums.x / n;
  const float variance = fmaxf(sums.y / n - mean_offset * mean_offset, 0.f);
  const float mean = shift + mean_offset;
  const float inverse_std = rsqrtf(variance + eps);
  auto normalise = [&](float v) {
    const float r = (v - mean) * inverse_std;
    return relu && r < 0.f ? 0.f : r;  // not fmaxf, which would turn a NaN into 0: relu keeps it
  };
  if (vectorized) {
    const auto* in_packs = reinterpret_cast<const Pack<T>*>(in);
    auto* out_packs = reinterpret_cast<Pack<T>*>(out);
    for (int64_t i = threadIdx.x; i < packs; i += blockDim.x) {
      Pack<T> p = in_packs[i];
#pragma unroll
      for (int j = 0; j < kPack; ++j) p.v[j] = from_float<T>(normalise(to_float(p.v[j])));
      out_packs[i] = p;
    }
  } else {
    for (int64_t i = threadIdx.x; i < plane_size; i += blockDim.x) out[i] = from_float<T>(normalise(to_float(in[i])));
  }
}

template <typename T>
const char* launch_typed(const void* x, void* y, int64_t planes, int64_t plane_size, float eps, bool relu,
                         cudaStream_t stream) {
  if (planes <= 0 || plane_size <= 0) return nullptr;
  // Large planes (the backbone's 1/2 and 1/4 levels) take a full block; small ones need fewer
  // threads than elements per pass.
  const unsigned threads = plane_size >= 16384 ? 1024 : (plane_size >= 2048 ? 512 : 128);
  const auto* in = static_cast<const T*>(x);
  auto* out = static_cast<T*>(y);
  const bool aligned = reinterpret_cast<uintptr_t>(x) % 16 == 0 && reinterpret_cast<uintptr_t>(y) % 16 == 0;
  if (aligned && plane_size % Pack<T>::kSize == 0) {
    instance_norm_kernel<T, true><<<static_cast<unsigned>(planes), threads, 0, stream>>>(in, out, plane_size, eps, relu);
  } else {
    instance_norm_kernel<T, false><<<static_cast<unsigned>(planes), threads, 0, stream>>>(in, out, plane_size, eps, relu);
  }
  const cudaError_t status = cudaGetLastError();
  return status == cudaSuccess ? nullptr : cudaGetErrorString(status);
}

}  // namespace

const char* launch_instance_norm(const void* x, void* y, ElementType type, int64_t planes, int64_t plane_size,
                                 float eps, bool relu, cudaStream_t stream) {
  if (planes > 2147483647LL) return "instance norm: more planes than a grid holds";
  switch (type) {
    case ElementType::kFloat32:
      return launch_typed<float>(x, y, planes, plane_size, eps, relu, stream);
    case ElementType::kFloat16:
      return launch_typed<__half>(x, y, planes, plane_size, eps, relu, stream);
    case ElementType::kBFloat16:
      return launch_typed<__nv_bfloat16>(x, y, planes, plane_size, eps, relu, stream);
  }
  return "instance norm: unknown element type";
}

}  // namespace sfvo::unimatch::cuda
