#include "sfvo/core/cuda_math.h"

#include <ATen/Context.h>

namespace sfvo {

void configure_cuda_math(bool tf32, bool autotune) {
  at::globalContext().setAllowTF32CuBLAS(tf32);
  at::globalContext().setAllowTF32CuDNN(tf32);
  at::globalContext().setBenchmarkCuDNN(autotune);
}

}  // namespace sfvo
