// sfvo_bench attention: one attention of each shape the networks run at 480x640, timed per way of
// computing it, so that a frame profile's attention share can be read against what the card does
// with the same work:
//   head    the confidence head's global attention (4 heads of width 32 over the 60x80 tokens);
//   window  UniMatch's split-window attention at 1/8 (2 x 2 windows of 1200 tokens, width 128,
//           both images), plain and with the shifted layers' mask;
// and the ways:
//   sdpa    our single_head_attention as the networks call it (fused kernels on CUDA), at the
//           inputs' dtype: fp32 (strict), tf32 (float32 inputs with TF32 allowed: float16
//           kernels), bf16, fp16;
//   matrix  scores by bmm, softmax, bmm (TF32 products on CUDA with --tf32): the unfused reference.
// Each row: median ms, TFLOP/s of the two products, peak memory and the largest difference from
// the float64 reference of the same inputs.
#include <ATen/Context.h>
#include <cxxopts.hpp>

#include <cstdio>
#include <string>
#include <vector>

#include "sfvo/core/timer.h"
#include "sfvo/model/unimatch/attention.h"
#include "tools/bench/network_bench_support.h"

namespace sfvo::bench {
namespace {

struct Shape {
  const char* name;
  int64_t n, l, e;
  bool masked;
};

// The whole score matrix at once: a block larger than any of these shapes' scores.
constexpr int64_t kWholeMatrix = int64_t{1} << 40;

}  // namespace

int run_attention(int argc, char** argv) {
  cxxopts::Options options("sfvo_bench attention", "One attention of each network shape at 480x640, per way");
  options.add_options()
      ("device", "cpu, cuda or auto", cxxopts::value<std::string>()->default_value("auto"))
      ("tf32", "TF32 products for the matrix way (CUDA)")
      ("iters", "timed repetitions", cxxopts::value<int>()->default_value("20"))
      ("h,help", "print this help");
  const auto args = options.parse(argc, argv);
  if (printed_help(options, args)) return 0;
  const auto device = pick_device(args["device"].as<std::string>());
  const int iters = args["iters"].as<int>();
  if (iters < 1) throw InputError("expected --iters >= 1");
  configure_cuda_math(args.count("tf32") > 0);
  torch::NoGradGuard no_grad;
  const std::vector<Shape> shapes = {{"head", 4, 4800, 32, false},
                                     {"window", 8, 1200, 128, false},
                                     {"window+mask", 8, 1200, 128, true}};
  std::vector<std::pair<std::string, torch::Dtype>> dtypes = {{"fp32", torch::kFloat32}};
  if (device.is_cuda()) {
    dtypes.push_back({"bf16", torch::kBFloat16});
    dtypes.push_back({"fp16", torch::kHalf});
  }
  std::printf("sfvo_bench attention: LibTorch %s, %s, TF32 %s\n", compat::torch_version().c_str(), device.str().c_str(),
              args.count("tf32") ? "on" : "off");
  for (const auto& shape : shapes) {
    torch::manual_seed(0);
    const auto f32 = torch::TensorOptions().device(device).dtype(torch::kFloat32);
    // Layer-normed tokens through a projection: unit-scale entries.
    const auto q = torch::randn({shape.n, shape.l, shape.e}, f32), k = torch::randn({shape.n, shape.l, shape.e}, f32),
               v = torch::randn({shape.n, shape.l, shape.e}, f32);
    torch::Tensor mask;
    if (shape.masked) {  // 4 windows, each a random half of its key pairs masked off
      mask = torch::where(torch::rand({4, shape.l, shape.l}, f32) < 0.5, torch::zeros({}, f32), torch::full({}, -100.0, f32));
    }
    const auto f64 = [](const torch::Tensor& t) { return t.defined() ? t.to(torch::kFloat64) : t; };
    const auto expected = unimatch::blockwise_attention(f64(q), f64(k), f64(v), f64(mask), kWholeMatrix);
    const double flops = 4.0 * static_cast<double>(shape.n) * shape.l * shape.l * shape.e;
    auto time_way = [&](const std::string& way, const std::string& dtype_name, auto&& attend) {
      torch::Tensor out = attend();  // warm-up: kernel choice, workspace
      std::vector<double> ms;
      reset_peak_memory(device);
      for (int i = 0; i < iters; ++i) {
        Stopwatch watch(device);
        out = attend();
        ms.push_back(watch.elapsed_s() * 1e3);
      }
      const double t = median(ms);
      const double error = (out.to(torch::kFloat64) - expected).abs().max().item<double>();
      std::printf("attention %-11s %-6s %-4s %8.3f ms %8.1f TFLOP/s  peak %8.1f MiB  max |err| %.2e\n", shape.name,
                  way.c_str(), dtype_name.c_str(), t, flops / (t * 1e-3) / 1e12, peak_memory_mib(device), error);
      std::fflush(stdout);
    };
    const bool tf32 = args.count("tf32") > 0;
    for (const auto& [name, dtype] : dtypes) {
      const auto qd = q.to(dtype), kd = k.to(dtype), vd = v.to(dtype);
      // Float32 inputs twice on CUDA: strict, and with TF32 allowed (float16 kernels, see
      // attention_in_half_under_tf32).
      if (dtype == torch::kFloat32) at::globalContext().setAllowTF32CuBLAS(false);
      time_way("sdpa", name, [&] { return unimatch::single_head_attention(qd, kd, vd, mask); });
      if (dtype == torch::kFloat32 && device.is_cuda()) {
        at::globalContext().setAllowTF32CuBLAS(true);
        time_way("sdpa", "tf32", [&] { return unimatch::single_head_attention(qd, kd, vd, mask); });
      }
      at::globalContext().setAllowTF32CuBLAS(tf32);
    }
    // What a bmm-softmax-bmm costs without blocking.
    time_way("matrix", tf32 && device.is_cuda() ? "tf32" : "fp32",
             [&] { return unimatch::blockwise_attention(q, k, v, mask, kWholeMatrix); });
  }
  return 0;
}

}  // namespace sfvo::bench
