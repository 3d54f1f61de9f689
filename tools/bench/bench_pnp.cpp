// sfvo_bench pnp: per-iteration time of the bidirectional PnP solver at the size SFVO solves
// (480x640 at 1/8 is 60x80 correspondences per direction), next to OpenCV's PnP on the same data.
#ifdef SFVO_FULL_BUILD
#include <opencv2/calib3d.hpp>
#endif

#include <cxxopts.hpp>

#include <algorithm>
#include <sstream>
#include <stdexcept>
#include <cstdio>
#include <string>
#include <vector>

#include "sfvo/core/error.h"
#include "sfvo/core/timer.h"
#include "sfvo/core/torch_compat.h"
#include "sfvo/solver/fused_pnp.h"
#include "sfvo/solver/synthetic_problem.h"
#include "tools/bench/benchmarks.h"
#include "tools/bench/cuda_graph_step.h"

namespace sfvo::bench {
namespace {

PnpProblem to_device(const PnpProblem& problem, torch::Device device, torch::Dtype dtype) {
  PnpProblem out = problem;
  for (auto* c : {&out.forward, &out.backward}) {
    for (auto* t : {&c->points, &c->bearings, &c->rotation_weights, &c->translation_weights}) *t = t->to(device, dtype);
  }
  return out;
}

// Median seconds of `repeats` timed runs after `warmup` untimed ones.
template <typename F>
double median_seconds(F&& run, torch::Device device, int warmup, int repeats) {
  for (int i = 0; i < warmup; ++i) run();
  std::vector<double> times;
  for (int i = 0; i < repeats; ++i) {
    Stopwatch watch(device);
    run();
    times.push_back(watch.elapsed_s());
  }
  std::sort(times.begin(), times.end());
  return times[times.size() / 2];
}

#ifdef SFVO_FULL_BUILD
double opencv_seconds(const SyntheticProblem& data, int method, bool ransac, int repeats) {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  const auto X = data.problem.forward.points[0].contiguous();
  const auto b = data.problem.forward.bearings[0].contiguous();
  const auto* x = X.data_ptr<double>();
  const auto* u = b.data_ptr<double>();
  for (int64_t i = 0; i < X.size(0); ++i) {
    object.emplace_back(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
    image.emplace_back(500.0 * u[3 * i] / u[3 * i + 2], 500.0 * u[3 * i + 1] / u[3 * i + 2]);
  }
  const cv::Mat K = (cv::Mat_<double>(3, 3) << 500.0, 0, 0, 0, 500.0, 0, 0, 0, 1);
  return median_seconds(
      [&] {
        cv::Mat rvec, tvec;
        if (ransac) {
          cv::solvePnPRansac(object, image, K, cv::noArray(), rvec, tvec, false, 100, 2.0f, 0.99, cv::noArray(), method);
        } else {
          cv::solvePnP(object, image, K, cv::noArray(), rvec, tvec, false, method);
        }
      },
      torch::kCPU, 1, repeats);
}

#endif

}  // namespace

int run_pnp(int argc, char** argv) {
  cxxopts::Options parser("sfvo_bench pnp", "Per-iteration time of the bidirectional PnP solver");
  parser.add_options()("device", "cpu, cuda or all", cxxopts::value<std::string>()->default_value("all"))(
      "iterations", "solver iterations per solve", cxxopts::value<int>()->default_value("20"))(
      "repeats", "timed solves per configuration (median reported)", cxxopts::value<int>()->default_value("20"))(
      "height", "feature map height (1/8 of the image)", cxxopts::value<int>()->default_value("60"))(
      "width", "feature map width (1/8 of the image)", cxxopts::value<int>()->default_value("80"))(
      "wahba", "rotation updates of the tensor path to time: svd, quaternion (comma-separated)",
      cxxopts::value<std::string>()->default_value("svd,quaternion"))(
      "no-fused", "leave out the fused solve (one kernel on CUDA, a host loop on the CPU)")("h,help", "usage");
  const auto args = parser.parse(argc, argv);
  if (printed_help(parser, args)) return 0;
  const std::string device_flag = args["device"].as<std::string>();
  const int iterations = args["iterations"].as<int>();
  const int repeats = args["repeats"].as<int>();
  const int64_t per_direction = int64_t{args["height"].as<int>()} * args["width"].as<int>();
  std::vector<torch::Device> devices;
  if (device_flag == "cpu" || device_flag == "all") devices.emplace_back(torch::kCPU);
  if ((device_flag == "cuda" || device_flag == "all") && compat::cuda_available()) devices.emplace_back(torch::kCUDA);
  if (device_flag == "cuda" && devices.empty()) {
    std::fprintf(stderr, "sfvo_bench pnp: --device cuda, but no CUDA device is visible\n");
    return 2;
  }

  std::printf("PnP solver, N = 2 x %lld correspondences (both directions), K = %d, LibTorch %s, %d CPU threads\n",
              static_cast<long long>(per_direction), iterations, compat::torch_version().c_str(), torch::get_num_threads());
  std::printf("%-6s %-10s %-8s %3s %14s %14s\n", "device", "wahba", "dtype", "B", "ms / iteration", "ms / solve");
  std::vector<WahbaMethod> methods;
  std::stringstream list(args["wahba"].as<std::string>());
  for (std::string item; std::getline(list, item, ',');) {
    try {
      methods.push_back(wahba_method_from_string(item));
    } catch (const std::invalid_argument& e) {
      throw InputError(std::string("--wahba: ") + e.what());
    }
  }
  struct Variant {
    std::string label;
    PnpOptions options;
  };
  std::vector<Variant> variants;
  for (const auto method : methods) {
    PnpOptions options;
    options.iterations = iterations;
    options.wahba = method;
    options.implementation = PnpImplementation::kTensor;
    variants.push_back({to_string(method), options});
  }
  if (!args.count("no-fused")) {
    PnpOptions options;
    options.iterations = iterations;
    options.implementation = PnpImplementation::kFused;
    variants.push_back({"fused", options});
  }
  for (const auto& device : devices) {
    for (const auto& variant : variants) {
      if (variant.label == "fused" && device.is_cuda() && !fused_solver_has_cuda_kernel()) {
        std::printf("cuda   fused      (this build has no CUDA kernel: configure with nvcc and a CUDA LibTorch)\n");
        continue;
      }
      PnpSolver solver(variant.options);
      for (auto dtype : {torch::kFloat32, torch::kFloat64}) {
        for (int64_t batch : {1, 8}) {
          torch::manual_seed(1);
          SyntheticSpec spec;
          spec.batch = batch;
          spec.points = per_direction;
          const auto problem = to_device(make_problem(spec).problem, device, dtype);
          torch::NoGradGuard no_grad;
          const double seconds = median_seconds([&] { solver->forward(problem); }, device, 3, repeats);
          std::printf("%-6s %-10s %-8s %3lld %14.4f %14.3f\n", device.is_cuda() ? "cuda" : "cpu", variant.label.c_str(),
                      dtype == torch::kFloat32 ? "float32" : "float64", static_cast<long long>(batch),
                      1e3 * seconds / iterations, 1e3 * seconds);
        }
      }
    }
    // The sync-free update makes the whole K-iteration solve one capturable sequence of kernels:
    // replaying it as a CUDA graph removes the per-kernel launch cost that dominates at B = 1.
    if (device.is_cuda() && std::find(methods.begin(), methods.end(), WahbaMethod::kQuaternion) != methods.end()) {
      PnpOptions options;
      options.iterations = iterations;
      options.wahba = WahbaMethod::kQuaternion;
      PnpSolver solver(options);
      for (int64_t batch : {1, 8}) {
        torch::manual_seed(1);
        SyntheticSpec spec;
        spec.batch = batch;
        spec.points = per_direction;
        const auto problem = to_device(make_problem(spec).problem, device, torch::kFloat32);
        torch::NoGradGuard no_grad;
        const auto graph = time_cuda_graph([&] { solver->forward(problem); }, [](int) {}, device, 3, repeats);
        if (graph.error.empty()) {
          std::printf("%-6s %-10s %-8s %3lld %14.4f %14.3f\n", "cuda", "quat+graph", "float32",
                      static_cast<long long>(batch), graph.ms_per_frame / iterations, graph.ms_per_frame);
        } else {
          std::printf("cuda   quat+graph B=%lld capture failed: %s\n", static_cast<long long>(batch), graph.error.c_str());
        }
      }
    }
  }
#ifdef SFVO_FULL_BUILD
  torch::manual_seed(1);
  SyntheticSpec spec;
  spec.batch = 1;
  spec.points = per_direction;
  const auto data = make_problem(spec);
  std::printf("OpenCV %s on the %lld forward correspondences (CPU, one problem):\n", CV_VERSION,
              static_cast<long long>(per_direction));
  std::printf("  solvePnP SQPNP          %10.3f ms / solve\n", 1e3 * opencv_seconds(data, cv::SOLVEPNP_SQPNP, false, 5));
  std::printf("  solvePnP ITERATIVE      %10.3f ms / solve\n", 1e3 * opencv_seconds(data, cv::SOLVEPNP_ITERATIVE, false, 5));
  std::printf("  solvePnPRansac (100 it) %10.3f ms / solve\n", 1e3 * opencv_seconds(data, cv::SOLVEPNP_EPNP, true, 5));
#endif
  return 0;
}

}  // namespace sfvo::bench
