#pragma once

// What the whole-network benchmarks (sfvo_bench train, sfvo, e2e) share: device choice, random
// inputs, medians and the precision under which a body runs.

#include <string>
#include <vector>

#include "sfvo/core/cuda_math.h"
#include "sfvo/core/error.h"
#include "sfvo/core/torch_compat.h"
#include "sfvo/model/sfvo_network.h"
#include "tools/bench/benchmarks.h"

namespace sfvo::bench {

/// "cpu", "cuda" or "auto" (CUDA where visible). Throws InputError otherwise.
torch::Device pick_device(const std::string& name);
/// A frame pair of random textures with KITTI-like intrinsics (f = 0.9 W) and a 0.54 m baseline.
model::SfvoInputs make_inputs(int64_t batch, const Size& size, const torch::Device& device);
double median(std::vector<double> values);

/// Runs `body` under the precision's CUDA autocast ("fp32": none; "bf16", "fp16").
template <class Body>
void with_precision(const std::string& precision, Body&& body) {
  if (precision == "fp32") return body();
  if (precision != "bf16" && precision != "fp16") {
    throw InputError("expected precisions fp32, bf16 or fp16, got '" + precision + "'");
  }
  compat::CudaAutocastGuard autocast(precision == "bf16" ? torch::kBFloat16 : torch::kHalf);
  body();
}

}  // namespace sfvo::bench
