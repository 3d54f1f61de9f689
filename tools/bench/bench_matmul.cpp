// sfvo_bench matmul: the device's measured matrix throughput (square products of random matrices,
// fp32, fp32 with TF32, bf16, fp16), the denominator of the roofline in docs/benchmarks.md.
#include <cxxopts.hpp>

#include <cstdio>
#include <vector>

#include "sfvo/core/timer.h"
#include "tools/bench/network_bench_support.h"

namespace sfvo::bench {

int run_matmul(int argc, char** argv) {
  cxxopts::Options options("sfvo_bench matmul", "Matrix product throughput of the device");
  options.add_options()
      ("side", "matrix side", cxxopts::value<int64_t>()->default_value("8192"))
      ("device", "cpu, cuda or auto", cxxopts::value<std::string>()->default_value("auto"))
      ("iters", "timed products", cxxopts::value<int>()->default_value("10"))
      ("h,help", "print this help");
  const auto args = options.parse(argc, argv);
  if (printed_help(options, args)) return 0;
  const auto device = pick_device(args["device"].as<std::string>());
  const int64_t n = args["side"].as<int64_t>();
  const int iters = args["iters"].as<int>();
  if (n < 1 || iters < 1) throw InputError("expected --side >= 1 and --iters >= 1");
  struct Mode {
    const char* name;
    torch::Dtype dtype;
    bool tf32;
  };
  std::vector<Mode> modes = {{"fp32", torch::kFloat32, false}};
  if (device.is_cuda()) {
    modes.push_back({"tf32", torch::kFloat32, true});
    modes.push_back({"bf16", torch::kBFloat16, false});
    modes.push_back({"fp16", torch::kHalf, false});
  }
  std::printf("sfvo_bench matmul: LibTorch %s, %s, %ldx%ld @ %ldx%ld, random data\n", compat::torch_version().c_str(),
              device.str().c_str(), static_cast<long>(n), static_cast<long>(n), static_cast<long>(n),
              static_cast<long>(n));
  torch::NoGradGuard no_grad;
  for (const auto& mode : modes) {
    configure_cuda_math(mode.tf32);
    torch::manual_seed(0);
    const auto opts = torch::TensorOptions().device(device).dtype(mode.dtype);
    const auto a = torch::randn({n, n}, opts), b = torch::randn({n, n}, opts);
    auto c = torch::matmul(a, b);  // warm-up: handles, kernel choice
    std::vector<double> seconds;
    for (int i = 0; i < iters + 2; ++i) {
      Stopwatch watch(device);
      c = torch::matmul(a, b);
      if (i >= 2) seconds.push_back(watch.elapsed_s());
    }
    const double tflops = 2.0 * static_cast<double>(n) * n * n / median(seconds) / 1e12;
    std::printf("matmul %-4s %9.1f TFLOP/s (median of %d)\n", mode.name, tflops, iters);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace sfvo::bench
