// sfvo_bench match: UniMatch bidirectional flow and stereo of one frame pair, per size, device
// and precision; prints the median time, the peak GPU memory and, for autocast, the deviation
// from the float32 outputs.
#include <cxxopts.hpp>

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "sfvo/checkpoint/load_into.h"
#include "sfvo/checkpoint/state_dict.h"
#include "sfvo/core/error.h"
#include "sfvo/core/timer.h"
#include "sfvo/core/torch_compat.h"
#include "sfvo/model/unimatch/unimatch.h"
#include "tools/bench/benchmarks.h"

namespace sfvo::bench {
namespace {

using unimatch::Task;

unimatch::UniMatch make_model(Task task, const std::string& checkpoint, const torch::Device& device) {
  unimatch::UniMatchOptions options;
  options.task = task;
  unimatch::UniMatch model(options);
  if (!checkpoint.empty()) checkpoint::load_into(*model, checkpoint::load_state_dict(checkpoint), checkpoint);
  model->eval();
  model->to(device);
  return model;
}

struct Timing {
  double median_ms = 0;
  torch::Tensor propagated, full_res;  // of the last run, float32 CPU
};

Timing time_model(unimatch::UniMatch& model, const torch::Tensor& a, const torch::Tensor& b, bool bidir,
                  const std::string& precision, int warmup, int iters, const torch::Device& device) {
  torch::NoGradGuard no_grad;
  unimatch::MatchRequest request;
  request.bidirectional = bidir;
  std::vector<double> times;
  unimatch::MatchOutput out;
  for (int i = 0; i < warmup + iters; ++i) {
    Stopwatch watch(device);
    if (precision == "fp32") {
      out = model->forward(a, b, request);
    } else {
      compat::CudaAutocastGuard autocast(precision == "bf16" ? torch::kBFloat16 : torch::kHalf);
      out = model->forward(a, b, request);
    }
    const double ms = watch.elapsed_s() * 1e3;
    if (i >= warmup) times.push_back(ms);
  }
  std::sort(times.begin(), times.end());
  return {times[times.size() / 2], out.propagated.to(torch::kCPU, torch::kFloat32),
          out.full_res.to(torch::kCPU, torch::kFloat32)};
}

}  // namespace

int run_match(int argc, char** argv) {
  cxxopts::Options options("sfvo_bench match", "UniMatch flow (bidirectional) and stereo timings");
  options.add_options()
      ("sizes", "HxW list", cxxopts::value<std::string>()->default_value("480x640,384x1248"))
      ("devices", "cpu,cuda", cxxopts::value<std::string>()->default_value("cpu,cuda"))
      ("precisions", "fp32,bf16,fp16 (autocast on CUDA only)", cxxopts::value<std::string>()->default_value("fp32,bf16,fp16"))
      ("flow-checkpoint", "weights for the flow model (default: random)", cxxopts::value<std::string>()->default_value(""))
      ("stereo-checkpoint", "weights for the stereo model (default: random)", cxxopts::value<std::string>()->default_value(""))
      ("warmup", "untimed runs", cxxopts::value<int>()->default_value("3"))
      ("iters", "timed runs", cxxopts::value<int>()->default_value("10"))
      ("cpu-iters", "timed runs on the CPU", cxxopts::value<int>()->default_value("3"))
      ("tf32", "allow TF32 matmuls/convolutions on CUDA for fp32")
      ("h,help", "print this help");
  const auto args = options.parse(argc, argv);
  if (printed_help(options, args)) return 0;
  const auto sizes = parse_sizes(args["sizes"].as<std::string>());
  const bool tf32 = args.count("tf32") > 0;
  std::printf("sfvo_bench match: LibTorch %s, %d CPU threads, TF32 %s\n", compat::torch_version().c_str(),
              torch::get_num_threads(), tf32 ? "on" : "off");
  for (const auto& device_name : split(args["devices"].as<std::string>())) {
    if (device_name != "cpu" && device_name != "cuda") throw InputError("expected devices cpu or cuda, got '" + device_name + "'");
    if (device_name == "cuda" && !torch::cuda::is_available()) {
      std::printf("cuda: skipped, no CUDA device visible\n");
      continue;
    }
    const torch::Device device = device_name == "cpu" ? torch::Device(torch::kCPU) : torch::Device(torch::kCUDA, 0);
    if (device.is_cuda()) {
      at::globalContext().setAllowTF32CuBLAS(tf32);
      at::globalContext().setAllowTF32CuDNN(tf32);
      at::globalContext().setBenchmarkCuDNN(true);
    }
    auto flow = make_model(Task::kFlow, args["flow-checkpoint"].as<std::string>(), device);
    auto stereo = make_model(Task::kStereo, args["stereo-checkpoint"].as<std::string>(), device);
    for (const auto& size : sizes) {
      torch::manual_seed(0);
      namespace F = torch::nn::functional;
      auto texture = [&] {
        const auto noise = torch::rand({1, 3, size.height / 4, size.width / 4});
        return (F::interpolate(noise, F::InterpolateFuncOptions().size(std::vector<int64_t>{size.height, size.width})
                                          .mode(torch::kBilinear).align_corners(false)) * 255).to(device);
      };
      const auto a = texture(), b = texture();
      const auto left = unimatch::normalize_imagenet(a), right = unimatch::normalize_imagenet(b);
      Timing flow_ref, stereo_ref;
      for (const auto& precision : split(args["precisions"].as<std::string>())) {
        if (precision != "fp32" && precision != "bf16" && precision != "fp16") throw InputError("expected precisions fp32, bf16 or fp16, got '" + precision + "'");
        if (precision != "fp32" && !device.is_cuda()) continue;
        const int iters = device.is_cuda() ? args["iters"].as<int>() : args["cpu-iters"].as<int>();
        const int warmup = device.is_cuda() ? args["warmup"].as<int>() : 1;
        for (const bool is_flow : {true, false}) {
          reset_peak_memory(device);
          auto& model = is_flow ? flow : stereo;
          const auto timing = is_flow ? time_model(model, a, b, true, precision, warmup, iters, device)
                                      : time_model(model, left, right, false, precision, warmup, iters, device);
          auto& ref = is_flow ? flow_ref : stereo_ref;
          std::printf("%-12s %4ldx%-5ld %-4s %-4s %9.2f ms", is_flow ? "flow-bidir" : "stereo", static_cast<long>(size.height),
                      static_cast<long>(size.width), device_name.c_str(), precision.c_str(), timing.median_ms);
          if (device.is_cuda()) std::printf("  peak %8.1f MiB", peak_memory_mib(device));
          if (precision == "fp32") {
            ref = timing;
          } else if (ref.propagated.defined()) {
            std::printf("  vs fp32: 1/8 max %.3g mean %.3g px(1/8), full max %.3g mean %.3g px",
                        (timing.propagated - ref.propagated).abs().max().item<double>(),
                        (timing.propagated - ref.propagated).abs().mean().item<double>(),
                        (timing.full_res - ref.full_res).abs().max().item<double>(),
                        (timing.full_res - ref.full_res).abs().mean().item<double>());
          }
          std::printf("\n");
          std::fflush(stdout);
        }
      }
    }
  }
  return 0;
}

}  // namespace sfvo::bench
