#include "sfvo/core/timer.h"

#include "sfvo/core/torch_compat.h"

namespace sfvo {

void Stopwatch::synchronize() {
  if (device_.is_cuda()) compat::cuda_synchronize(device_);
}

}  // namespace sfvo
