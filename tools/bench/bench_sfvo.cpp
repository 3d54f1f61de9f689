// sfvo_bench train | sfvo: the whole SFVO network. `train` times optimizer steps (forward, the full
// supervised loss, backward, AdamW) per size, batch and precision; `sfvo` times one frame pair of
// inference (UniMatch stereo x2 + bidirectional flow, confidence head, K solver iterations).
// Both print the median time, throughput and peak GPU memory; random weights and textures (the
// cost does not depend on them).
#include <cxxopts.hpp>

#include <cstdio>
#include <string>
#include <vector>

#include "sfvo/core/timer.h"
#include "sfvo/core/torch_compat.h"
#include "sfvo/model/sfvo_network.h"
#include "sfvo/model/sfvo_objective.h"
#include "tools/bench/network_bench_support.h"

namespace sfvo::bench {
namespace {

cxxopts::Options common_options(const std::string& name, const std::string& what, const std::string& sizes,
                                const std::string& batches) {
  cxxopts::Options options(name, what);
  options.add_options()
      ("sizes", "HxW list (multiples of 32)", cxxopts::value<std::string>()->default_value(sizes))
      ("batches", "batch sizes", cxxopts::value<std::string>()->default_value(batches))
      ("precisions", "fp32,bf16,fp16 (autocast: CUDA only)", cxxopts::value<std::string>()->default_value("fp32,bf16"))
      ("device", "cpu, cuda or auto", cxxopts::value<std::string>()->default_value("auto"))
      ("iterations", "solver iterations K", cxxopts::value<int>()->default_value("20"))
      ("warmup", "untimed runs", cxxopts::value<int>()->default_value("3"))
      ("iters", "timed runs", cxxopts::value<int>()->default_value("10"))
      ("tf32", "allow TF32 matmuls/convolutions on CUDA for fp32")
      ("h,help", "print this help");
  return options;
}

}  // namespace

int run_train(int argc, char** argv) {
  auto options = common_options("sfvo_bench train", "SFVO training step timings", "320x640,352x1216", "4,8");
  const auto args = options.parse(argc, argv);
  if (printed_help(options, args)) return 0;
  const auto device = pick_device(args["device"].as<std::string>());
  configure_cuda_math(args.count("tf32") > 0);
  std::printf("sfvo_bench train: LibTorch %s, %s, TF32 %s, AdamW, full supervised loss, K = %d\n",
              compat::torch_version().c_str(), device.str().c_str(), args.count("tf32") ? "on" : "off",
              args["iterations"].as<int>());
  PnpOptions solver;
  solver.iterations = args["iterations"].as<int>();
  for (const auto& size : parse_sizes(args["sizes"].as<std::string>())) {
    for (const auto& batch_text : split(args["batches"].as<std::string>())) {
      const int64_t batch = std::stoll(batch_text);
      for (const auto& precision : split(args["precisions"].as<std::string>())) {
        if (precision != "fp32" && !device.is_cuda()) continue;
        // A size that does not fit the card is a figure too (where the memory ends), not a crash.
        try {
          torch::manual_seed(0);
          model::SfvoNetwork network(model::SfvoNetworkOptions{}, solver);
          network->to(device);
          network->train();
          torch::optim::AdamW optimizer(network->parameters(), torch::optim::AdamWOptions(1e-4));
          const auto inputs = make_inputs(batch, size, device);
          auto T = torch::eye(4).unsqueeze(0).repeat({batch, 1, 1});
          T.select(1, 2).select(1, 3).fill_(-0.8);  // 0.8 m forward
          T = T.to(device);
          std::vector<double> times;
          reset_peak_memory(device);
          bool finite = true;
          const int warmup = args["warmup"].as<int>(), iters = args["iters"].as<int>();
          for (int i = 0; i < warmup + iters; ++i) {
            Stopwatch watch(device);
            optimizer.zero_grad();
            loss::LossTerms terms;
            with_precision(precision, [&] {
              const auto out = network->forward(inputs);
              terms = model::supervised_loss(inputs, out, T);
            });
            terms.total.backward();
            optimizer.step();
            finite = finite && std::isfinite(terms.total.item<double>());
            if (i >= warmup) times.push_back(watch.elapsed_s() * 1e3);
          }
          const double ms = median(times);
          std::printf("train %4ldx%-5ld B=%-2ld %-4s %9.1f ms/step %8.2f samples/s", static_cast<long>(size.height),
                      static_cast<long>(size.width), static_cast<long>(batch), precision.c_str(), ms, batch * 1e3 / ms);
          if (device.is_cuda()) std::printf("  peak %8.1f MiB", peak_memory_mib(device));
          std::printf("%s\n", finite ? "" : "  (non-finite loss)");
        } catch (const c10::Error& error) {
          if (std::string(error.what()).find("out of memory") == std::string::npos) throw;
          std::printf("train %4ldx%-5ld B=%-2ld %-4s out of memory\n", static_cast<long>(size.height),
                      static_cast<long>(size.width), static_cast<long>(batch), precision.c_str());
        }
        std::fflush(stdout);
      }
    }
  }
  return 0;
}

int run_sfvo(int argc, char** argv) {
  auto options = common_options("sfvo_bench sfvo", "SFVO inference timings per frame pair", "480x640,384x1248", "1");
  const auto args = options.parse(argc, argv);
  if (printed_help(options, args)) return 0;
  const auto device = pick_device(args["device"].as<std::string>());
  configure_cuda_math(args.count("tf32") > 0);
  std::printf("sfvo_bench sfvo: LibTorch %s, %s, TF32 %s, K = %d, no_grad\n", compat::torch_version().c_str(),
              device.str().c_str(), args.count("tf32") ? "on" : "off", args["iterations"].as<int>());
  PnpOptions solver;
  solver.iterations = args["iterations"].as<int>();
  torch::manual_seed(0);
  model::SfvoNetwork network(model::SfvoNetworkOptions{}, solver);
  network->to(device);
  network->eval();
  torch::NoGradGuard no_grad;
  for (const auto& size : parse_sizes(args["sizes"].as<std::string>())) {
    for (const auto& batch_text : split(args["batches"].as<std::string>())) {
      const int64_t batch = std::stoll(batch_text);
      const auto inputs = make_inputs(batch, size, device);
      for (const auto& precision : split(args["precisions"].as<std::string>())) {
        if (precision != "fp32" && !device.is_cuda()) continue;
        std::vector<double> times;
        reset_peak_memory(device);
        const int warmup = device.is_cuda() ? args["warmup"].as<int>() : 1;
        const int iters = args["iters"].as<int>();
        bool valid = true;
        for (int i = 0; i < warmup + iters; ++i) {
          Stopwatch watch(device);
          with_precision(precision, [&] { valid = network->forward(inputs).pose.valid.all().item<bool>(); });
          if (i >= warmup) times.push_back(watch.elapsed_s() * 1e3);
        }
        const double ms = median(times);
        std::printf("sfvo  %4ldx%-5ld B=%-2ld %-4s %9.1f ms/pair %8.2f pairs/s", static_cast<long>(size.height),
                    static_cast<long>(size.width), static_cast<long>(batch), precision.c_str(), ms, batch * 1e3 / ms);
        if (device.is_cuda()) std::printf("  peak %8.1f MiB", peak_memory_mib(device));
        std::printf("%s\n", valid ? "" : "  (solver flagged a problem)");
        std::fflush(stdout);
      }
    }
  }
  return 0;
}

}  // namespace sfvo::bench
