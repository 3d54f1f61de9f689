#pragma once

// Element types of the project's own UniMatch kernels, and (in nvcc's translation units) their
// conversions to and from float32, the precision the kernels compute in. Free of LibTorch.

namespace sfvo::unimatch::cuda {

enum class ElementType { kFloat32, kFloat16, kBFloat16 };

}  // namespace sfvo::unimatch::cuda

#if defined(__CUDACC__)
#include <cuda_bf16.h>
#include <cuda_fp16.h>

namespace sfvo::unimatch::cuda {

__device__ inline float to_float(float x) { return x; }
__device__ inline float to_float(__half x) { return __half2float(x); }
__device__ inline float to_float(__nv_bfloat16 x) { return __bfloat162float(x); }

template <typename T>
__device__ inline T from_float(float x);
template <>
__device__ inline float from_float<float>(float x) {
  return x;
}
template <>
__device__ inline __half from_float<__half>(float x) {
  return __float2half_rn(x);
}
template <>
__device__ inline __nv_bfloat16 from_float<__nv_bfloat16>(float x) {
  return __float2bfloat16_rn(x);
}

}  // namespace sfvo::unimatch::cuda
#endif
