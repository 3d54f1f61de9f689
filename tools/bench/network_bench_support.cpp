#include "tools/bench/network_bench_support.h"

#include <algorithm>

namespace sfvo::bench {

torch::Device pick_device(const std::string& name) {
  if (name == "cpu") return torch::kCPU;
  if (name == "cuda" || name == "auto") {
    if (torch::cuda::is_available()) return torch::Device(torch::kCUDA, 0);
    if (name == "cuda") throw InputError("--device cuda: no CUDA device is visible");
    return torch::kCPU;
  }
  throw InputError("expected --device cpu, cuda or auto, got '" + name + "'");
}

model::SfvoInputs make_inputs(int64_t batch, const Size& size, const torch::Device& device) {
  torch::manual_seed(0);
  model::SfvoInputs in;
  in.left_t = random_texture(batch, size, device);
  in.right_t = random_texture(batch, size, device);
  in.left_t1 = random_texture(batch, size, device);
  in.right_t1 = random_texture(batch, size, device);
  const double f = 0.9 * static_cast<double>(size.width);
  in.intrinsics = torch::tensor({f, f, (size.width - 1) / 2.0, (size.height - 1) / 2.0}, torch::kFloat32)
                      .view({1, 4}).repeat({batch, 1}).to(device);
  in.baseline_m = torch::full({batch}, 0.54f, torch::TensorOptions().device(device));
  return in;
}

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

}  // namespace sfvo::bench
