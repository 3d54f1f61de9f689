// sfvo_bench e2e: the steady-state cost per frame of SFVO over a sequence, as the odometry runs it:
// each new frame's stereo once (frame t's is kept from the step before, and the C++ network rows
// keep its flow CNN features too), the bidirectional flow,
// the correspondences, the confidence head and the PnP warm-started from the previous motion.
// Per precision it prints
//   network   the C++ network, one synchronisation per frame: the latency a caller sees;
//   stages    the same with a synchronisation after every stage (stereo, flow, geometry,
//             confidence, pnp), so each stage's share shows; the rest of the frame is overhead;
//   exported  the TorchScript model of sfvo_export through the inference loader, as sfvo_infer runs it (full build;
//             fp32 only: the trace fixes its precision);
//   graph     with --cuda-graph, one CUDA graph replay per frame of the whole step (CUDA LibTorch);
// with --profile PREFIX, a Chrome trace of --profile-frames network frames per precision
// (PREFIX.<precision>.json; LibTorch 2), for tools/gpu/summarise_trace.py; with --count-ops, the
// operators a network frame dispatches (on any device; the launching ones by name);
// each with the peak GPU memory. Random weights and textures: the cost does not depend on them.
#include <cxxopts.hpp>

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "sfvo/core/cuda_memory.h"
#include "sfvo/core/timer.h"
#include "sfvo/solver/fused_pnp.h"
#include "tools/bench/cuda_graph_step.h"
#include "tools/bench/kernel_profile.h"
#include "tools/bench/network_bench_support.h"
#include "tools/bench/operator_count.h"

#ifdef SFVO_FULL_BUILD
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include "sfvo/deploy/export.h"
#include "sfvo/pipeline/cuda_graph_network.h"
#include "sfvo/pipeline/model_file.h"
#endif

namespace sfvo::bench {
namespace {

struct Frames {
  std::vector<torch::Tensor> left, right;  // [1, 3, H, W] each
  torch::Tensor intrinsics, baseline;
  const torch::Tensor& l(int64_t k) const { return left[k % left.size()]; }
  const torch::Tensor& r(int64_t k) const { return right[k % right.size()]; }
};

Frames make_frames(const Size& size, int64_t count, const torch::Device& device) {
  Frames frames;
  for (int64_t k = 0; k < count; ++k) {
    const auto in = make_inputs(1, size, device);
    frames.left.push_back(k % 2 ? in.left_t1 : in.left_t);
    frames.right.push_back(k % 2 ? in.right_t1 : in.right_t);
    frames.intrinsics = in.intrinsics;
    frames.baseline = in.baseline_m;
  }
  return frames;
}

struct Measurement {
  double ms_per_frame = 0.0;
  double peak_mib = -1.0;
  double reserved_mib = -1.0;
  std::map<std::string, double> stage_ms;
};

// Runs `step(k)` for frames 1..warmup+iters and returns the median time of the timed ones.
template <class Step>
Measurement time_frames(const torch::Device& device, int warmup, int iters, Step&& step) {
  std::vector<double> times;
  reset_peak_memory(device);
  for (int k = 1; k <= warmup + iters; ++k) {
    Stopwatch watch(device);
    step(k);
    if (k > warmup) times.push_back(watch.elapsed_s() * 1e3);
  }
  const auto peaks = cuda_memory_peaks(device);
  return {median(times), peaks.allocated_mib, peaks.reserved_mib, {}};
}

// The odometry's loop over the C++ network: stereo of the new frame, then the pair with the kept
// stereo of the previous one, warm-started from the previous motion.
class NetworkSequence {
 public:
  NetworkSequence(model::SfvoNetwork network, const Frames& frames, bool reuse_flow_features)
      : network_(std::move(network)), frames_(frames), reuse_flow_features_(reuse_flow_features) {
    const auto options = frames.l(0).options();
    R_ = torch::eye(3, options).unsqueeze(0);
    t_ = torch::zeros({1, 3}, options);
    kept_ = network_->match_stereo(frames.l(0), frames.r(0));
    flow_features_ = network_->flow_features(frames.l(0));
  }

  void step(int64_t k) {
    const auto next = network_->match_stereo(frames_.l(k), frames_.r(k));
    model::SfvoInputs in;
    in.left_t = frames_.l(k - 1);
    in.left_t1 = frames_.l(k);
    in.intrinsics = frames_.intrinsics;
    in.baseline_m = frames_.baseline;
    in.R_init = R_;
    in.t_init = t_;
    if (reuse_flow_features_) in.flow_features_t = flow_features_;
    const auto out = network_->forward_with_stereo(in, kept_, next);
    R_ = out.pose.R_next_cur;
    t_ = out.pose.t_next_cur;
    kept_ = next;
    flow_features_ = out.flow_features_t1;
  }

 private:
  model::SfvoNetwork network_;
  const Frames& frames_;
  torch::Tensor R_, t_;
  model::StereoMatch kept_;
  bool reuse_flow_features_;
  torch::Tensor flow_features_;  // the flow model's CNN features of the last left image
};

void print_operator_count(const Size& size, const std::string& precision, const OperatorCount& count,
                          const std::map<std::string, int64_t>& launching_by_stage, int frames) {
  std::printf("e2e ops       %4ldx%-5ld %-4s per frame: %.0f dispatched, %.0f leaves, %.0f launching kernels\n",
              static_cast<long>(size.height), static_cast<long>(size.width), precision.c_str(),
              static_cast<double>(count.dispatched) / frames, static_cast<double>(count.leaves) / frames,
              static_cast<double>(count.launching) / frames);
  // Operators after the last stage (the step's own bookkeeping) are the difference.
  std::printf("e2e ops         launching by stage:");
  for (const char* stage : {"stereo", "flow", "geometry", "confidence", "pnp"}) {
    const auto it = launching_by_stage.find(stage);
    std::printf("  %s %.0f", stage, it == launching_by_stage.end() ? 0.0 : static_cast<double>(it->second) / frames);
  }
  std::printf("\n");
  std::vector<std::pair<int64_t, std::string>> by_count;
  for (const auto& [name, n] : count.launching_by_name) by_count.emplace_back(n, name);
  std::sort(by_count.rbegin(), by_count.rend());
  if (by_count.size() > 15) by_count.resize(15);
  for (const auto& [n, name] : by_count) {
    std::printf("e2e ops         %-36s %7.1f per frame\n", name.c_str(), static_cast<double>(n) / frames);
  }
  std::fflush(stdout);
}

void print_row(const char* what, const Size& size, const std::string& precision, const Measurement& m,
               const torch::Device& device) {
  std::printf("e2e %-9s %4ldx%-5ld %-4s %9.2f ms/frame %8.1f frames/s", what, static_cast<long>(size.height),
              static_cast<long>(size.width), precision.c_str(), m.ms_per_frame, 1e3 / m.ms_per_frame);
  if (device.is_cuda()) std::printf("  peak %8.1f MiB", m.peak_mib);
  if (device.is_cuda() && m.reserved_mib >= 0) std::printf("  reserved %8.1f MiB", m.reserved_mib);
  std::printf("\n");
  std::fflush(stdout);
}

}  // namespace

int run_e2e(int argc, char** argv) {
  cxxopts::Options options("sfvo_bench e2e", "SFVO per-frame latency over a sequence, by stage");
  options.add_options()
      ("sizes", "HxW list (multiples of 32)", cxxopts::value<std::string>()->default_value("480x640"))
      ("precisions", "fp32,bf16,fp16 (autocast: CUDA only)", cxxopts::value<std::string>()->default_value("fp32,bf16"))
      ("device", "cpu, cuda or auto", cxxopts::value<std::string>()->default_value("auto"))
      ("iterations", "solver iterations K (warm-started)", cxxopts::value<int>()->default_value("20"))
      ("wahba", "rotation update: auto, svd or quaternion", cxxopts::value<std::string>()->default_value("auto"))
      ("solver", "solver implementation: auto, tensor or fused", cxxopts::value<std::string>()->default_value("auto"))
      ("frames", "distinct frames the sequence cycles through", cxxopts::value<int64_t>()->default_value("6"))
      ("warmup", "untimed frames", cxxopts::value<int>()->default_value("5"))
      ("iters", "timed frames", cxxopts::value<int>()->default_value("30"))
      ("tf32", "allow TF32 matmuls/convolutions on CUDA for fp32")
      ("no-export", "skip the exported TorchScript model")
      ("export-norm-kernels", "export with the norms as sfvo:: operators (the fused CUDA kernels in the export)")
      ("recompute-flow-features", "recompute the flow CNN features of frame t (the C++ network rows keep frame t+1's)")
      ("cuda-graph", "also time a CUDA graph replay of each frame's step")
      ("profile", "write a profiler trace of the network per precision to PREFIX.<precision>.json",
       cxxopts::value<std::string>())
      ("profile-frames", "frames in each profiler trace", cxxopts::value<int>()->default_value("5"))
      ("count-ops", "count the operators of N network frames after the timed ones", cxxopts::value<int>()->default_value("0"))
      ("h,help", "print this help");
  const auto args = options.parse(argc, argv);
  if (printed_help(options, args)) return 0;
  const auto device = pick_device(args["device"].as<std::string>());
  configure_cuda_math(args.count("tf32") > 0);
  const int warmup = args["warmup"].as<int>(), iters = args["iters"].as<int>();
  const bool reuse_flow_features = args.count("recompute-flow-features") == 0;
  if (warmup < 0 || iters < 1) throw InputError("expected --warmup >= 0 and --iters >= 1");
  if (args["frames"].as<int64_t>() < 2) throw InputError("expected --frames >= 2");
  if (args.count("profile") && !kernel_profiler_available()) {
    throw InputError("--profile needs LibTorch 2.x, got " + compat::torch_version());
  }
  if (args["profile-frames"].as<int>() < 1) throw InputError("expected --profile-frames >= 1");
  const int count_frames = args["count-ops"].as<int>();
  if (count_frames < 0) throw InputError("expected --count-ops >= 0, got " + std::to_string(count_frames));
  PnpOptions solver;
  solver.iterations = args["iterations"].as<int>();
  try {
    solver.wahba = wahba_method_from_string(args["wahba"].as<std::string>());
    solver.implementation = pnp_implementation_from_string(args["solver"].as<std::string>());
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what());
  }
  std::printf("sfvo_bench e2e: LibTorch %s, %s, TF32 %s, K = %d, Wahba %s, solver %s (fused CUDA kernel %s), "
              "stereo once per frame, warm-started\n",
              compat::torch_version().c_str(), device.str().c_str(), args.count("tf32") ? "on" : "off",
              args["iterations"].as<int>(), args["wahba"].as<std::string>().c_str(),
              args["solver"].as<std::string>().c_str(), fused_solver_has_cuda_kernel() ? "built" : "not built");
  torch::manual_seed(0);
  model::SfvoNetwork network(model::SfvoNetworkOptions{}, solver);
  network->to(device);
  network->eval();
  torch::NoGradGuard no_grad;
  for (const auto& size : parse_sizes(args["sizes"].as<std::string>())) {
    const auto frames = make_frames(size, args["frames"].as<int64_t>(), device);
    for (const auto& precision : split(args["precisions"].as<std::string>())) {
      if (precision != "fp32" && !device.is_cuda()) continue;
      with_precision(precision, [&] {
        NetworkSequence sequence(network, frames, reuse_flow_features);
        print_row("network", size, precision, time_frames(device, warmup, iters, [&](int64_t k) { sequence.step(k); }),
                  device);

        std::map<std::string, std::vector<double>> stage_ms;
        Stopwatch clock(device);
        network->set_stage_listener([&](const char* stage) {
          stage_ms[stage].push_back(clock.elapsed_s() * 1e3);
          clock.restart();
        });
        std::vector<double> totals;
        for (int k = 1; k <= warmup + iters; ++k) {
          Stopwatch frame(device);
          clock.restart();
          sequence.step(k);
          if (k > warmup) totals.push_back(frame.elapsed_s() * 1e3);
        }
        network->set_stage_listener(nullptr);
        if (args.count("profile")) {
          // Frames after the timed ones, so the trace sees the steady state the figures describe.
          const std::string path = args["profile"].as<std::string>() + "." + precision + ".json";
          const int first = warmup + iters + 1, count = args["profile-frames"].as<int>();
          record_trace(path, device, [&] {
            for (int k = first; k < first + count; ++k) sequence.step(k);
          });
          std::printf("e2e profile   %4ldx%-5ld %-4s %d frames -> %s\n", static_cast<long>(size.height),
                      static_cast<long>(size.width), precision.c_str(), count, path.c_str());
        }
        if (count_frames > 0) {
          const int first = warmup + iters + 1;
          std::map<std::string, int64_t> stage_operators;
          int64_t stage_start = 0;
          network->set_stage_listener([&](const char* stage) {
            stage_operators[stage] += launching_operators_so_far() - stage_start;
            stage_start = launching_operators_so_far();
          });
          const auto count = count_operators([&] {
            for (int k = first; k < first + count_frames; ++k) {
              sequence.step(k);
              stage_start = launching_operators_so_far();
            }
          });
          network->set_stage_listener(nullptr);
          print_operator_count(size, precision, count, stage_operators, count_frames);
        }
        double sum = 0.0;
        std::printf("e2e stages    %4ldx%-5ld %-4s", static_cast<long>(size.height), static_cast<long>(size.width),
                    precision.c_str());
        for (const char* stage : {"stereo", "flow", "geometry", "confidence", "pnp"}) {
          auto& all = stage_ms[stage];
          const std::vector<double> timed(all.begin() + std::min<size_t>(all.size(), warmup), all.end());
          const double ms = median(timed);
          sum += ms;
          std::printf("  %s %.2f", stage, ms);
        }
        const double total = median(totals);
        std::printf("  overhead %.2f  (synchronised frame %.2f ms)\n", total - sum, total);
        std::fflush(stdout);
      });
#ifdef SFVO_FULL_BUILD
      // Mixed precision is traced into the export (autocast at trace time, none at run time).
      if (!args.count("no-export") && (precision == "fp32" || device.is_cuda())) {
        deploy::ExportOptions export_options;
        export_options.height = size.height;
        export_options.width = size.width;
        export_options.config_json = "{}";
        export_options.precision = deploy::export_precision_from_string(precision);
        export_options.norm_kernels = args.count("export-norm-kernels") > 0;
        auto module = deploy::export_network(network, export_options);
        // Through a file and the inference loader, as sfvo_infer runs it: `frame` per frame, then
        // `frame_pair_problem` and the solve (the fused kernel on CUDA).
        std::string directory = (std::filesystem::temp_directory_path() / "sfvo_bench_e2e_XXXXXX").string();
        if (mkdtemp(directory.data()) == nullptr) throw std::runtime_error("sfvo_bench e2e: cannot create " + directory);
        const std::string path = directory + "/model.pt";
        deploy::save_module(module, path);
        auto runtime = pipeline::torchscript_network(pipeline::load_sfvo_model(path, device));
        // One file and its folder, removed one by one: remove_all crashed here on the GPU machine
        // (LibTorch 2.11, GCC 13; session 23), after the model had loaded.
        std::filesystem::remove(path);
        std::filesystem::remove(directory);
        pipeline::NetworkInputs in;
        in.intrinsics = frames.intrinsics;
        in.baseline_m = frames.baseline;
        in.R_init = torch::eye(3, frames.l(0).options()).unsqueeze(0);
        in.t_init = torch::zeros({1, 3}, frames.l(0).options());
        const auto time_runtime = [&](pipeline::CorrespondenceNetwork& net) {
          in.R_init = torch::eye(3, frames.l(0).options()).unsqueeze(0);
          in.t_init = torch::zeros({1, 3}, frames.l(0).options());
          auto kept = net.stereo(frames.l(0), frames.r(0));
          return time_frames(device, warmup, iters, [&](int64_t k) {
            const auto next = net.stereo(frames.l(k), frames.r(k));
            in.left_t = frames.l(k - 1);
            in.left_t1 = frames.l(k);
            const auto fields = net.pair(in, kept, next);
            in.R_init = fields.R_next_cur;
            in.t_init = fields.t_next_cur;
            kept = next;
          });
        };
        print_row("exported", size, precision, time_runtime(*runtime), device);
        if (args.count("cuda-graph") && device.is_cuda()) {
          // As sfvo_infer --cuda-graph runs it: both methods replayed from graphs, inputs copied in
          // and outputs cloned out each frame.
          try {
            auto graphed = pipeline::cuda_graph_network(runtime);
            print_row("exp+graph", size, precision, time_runtime(*graphed), device);
          } catch (const std::runtime_error& e) {
            std::printf("e2e exp+graph %4ldx%-5ld %-4s capture failed: %s\n", static_cast<long>(size.height),
                        static_cast<long>(size.width), precision.c_str(), e.what());
          }
        }
      }
#endif
    }
  }
  // Graph captures last: a capture that fails can leave the CUDA generator in capture mode, which
  // would fail every later row of the run.
  if (args.count("cuda-graph") && device.is_cuda()) {
    // The SVD synchronises with the host and cannot be captured: where the tensor path runs (no
    // fused kernel, or --solver tensor) the graph takes the quaternion update (the same weights:
    // same seed and options otherwise).
    PnpOptions graph_solver = solver;
    if (graph_solver.wahba == WahbaMethod::kAuto) graph_solver.wahba = WahbaMethod::kQuaternion;
    torch::manual_seed(0);
    model::SfvoNetwork graph_network(model::SfvoNetworkOptions{}, graph_solver);
    graph_network->to(device);
    graph_network->eval();
    for (const auto& size : parse_sizes(args["sizes"].as<std::string>())) {
      const auto frames = make_frames(size, args["frames"].as<int64_t>(), device);
      for (const auto& precision : split(args["precisions"].as<std::string>())) {
        with_precision(precision, [&] {
          const auto graph =
              time_cuda_graph_step(graph_network, frames.left, frames.right, frames.intrinsics, frames.baseline, warmup, iters,
                                   reuse_flow_features);
          if (graph.error.empty()) {
            print_row("graph", size, precision, {graph.ms_per_frame, graph.peak_mib, graph.reserved_mib, {}}, device);
          } else {
            std::printf("e2e graph     %4ldx%-5ld %-4s capture failed: %s\n", static_cast<long>(size.height),
                        static_cast<long>(size.width), precision.c_str(), graph.error.c_str());
          }
        });
      }
    }
  }
  return 0;
}

}  // namespace sfvo::bench
