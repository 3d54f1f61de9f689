// sfvo_bench precision: what mixed precision costs a trained checkpoint in accuracy and buys in
// speed. Runs the odometry (each pair's solve warm-started from the previous pair's estimate) over
// the first pairs of a sequence with ground truth once per precision (CUDA autocast) and prints the
// median time per pair, the RPE-style rmse against ground truth, the difference from the fp32 run's
// poses, the pairs the solver flagged invalid and the peak GPU memory.
#include <cxxopts.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "sfvo/core/error.h"
#include "sfvo/core/timer.h"
#include "sfvo/core/torch_compat.h"
#include "sfvo/dataset/samples.h"
#include "sfvo/experiment/checkpoint_on_sequence.h"
#include "sfvo/experiment/sfvo_task.h"
#include "sfvo/geometry/so3.h"
#include "tools/bench/network_bench_support.h"

namespace sfvo::bench {
namespace {

// Motions T_next_cur per pair on the CPU in float64: R [1, 3, 3], t [1, 3] (metres).
struct Poses {
  std::vector<torch::Tensor> R, t;
};

// rmse and max of the translation [m] and rotation [deg] differences of b from a over the pairs kept.
struct Errors {
  double t_rmse = 0, t_max = 0, R_rmse = 0, R_max = 0;
};

Errors compare(const Poses& a, const Poses& b, const std::vector<bool>& keep) {
  Errors e;
  size_t n = 0;
  for (size_t k = 0; k < a.R.size(); ++k) {
    if (!keep[k]) continue;
    const double dt = (b.t[k] - a.t[k]).norm().item<double>();
    const double dR = rotation_angle(torch::matmul(b.R[k], a.R[k].transpose(1, 2))).item<double>() * 180.0 / M_PI;
    e.t_rmse += dt * dt, e.R_rmse += dR * dR, e.t_max = std::max(e.t_max, dt), e.R_max = std::max(e.R_max, dR);
    ++n;
  }
  e.t_rmse = n ? std::sqrt(e.t_rmse / n) : NAN;
  e.R_rmse = n ? std::sqrt(e.R_rmse / n) : NAN;
  return e;
}

}  // namespace

int run_precision(int argc, char** argv) {
  cxxopts::Options cli("sfvo_bench precision", "Accuracy and speed of a trained checkpoint per inference precision");
  cli.add_options()
      ("checkpoint", "SFVO training checkpoint", cxxopts::value<std::string>())
      ("dataset", "kitti, kitti-color, kitti-gray, euroc or rig",
       cxxopts::value<std::string>()->default_value("kitti-color"))
      ("root", "dataset root", cxxopts::value<std::string>())
      ("sequence", "sequence name", cxxopts::value<std::string>()->default_value("00"))
      ("pairs", "frame pairs to run (0: all)", cxxopts::value<int>()->default_value("60"))
      ("precisions", "fp32,bf16,fp16 (autocast: CUDA only)",
       cxxopts::value<std::string>()->default_value("fp32,bf16,fp16"))
      ("device", "cpu, cuda or auto", cxxopts::value<std::string>()->default_value("auto"))
      ("tf32", "allow TF32 matmuls/convolutions on CUDA for fp32")
      ("iterations", "solver iterations K (0: the checkpoint's)", cxxopts::value<int>()->default_value("0"))
      ("h,help", "print this help");
  const auto args = cli.parse(argc, argv);
  if (printed_help(cli, args)) return 0;
  if (!args.count("checkpoint")) throw InputError("--checkpoint: expected an SFVO training checkpoint, got none");
  if (!args.count("root")) throw InputError("--root: expected a dataset root, got none");
  const int iterations = args["iterations"].as<int>(), pairs_asked = args["pairs"].as<int>();
  if (iterations < 0 || iterations > 1000) {
    throw InputError("--iterations: expected 0..1000, got " + std::to_string(iterations));
  }
  if (pairs_asked < 0) throw InputError("--pairs: expected >= 0, got " + std::to_string(pairs_asked));
  auto precisions = split(args["precisions"].as<std::string>());
  for (const auto& p : precisions) {
    if (p != "fp32" && p != "bf16" && p != "fp16") {
      throw InputError("--precisions: expected fp32, bf16 or fp16, got '" + p + "'");
    }
  }
  // fp32 first: the other precisions are compared with its poses.
  std::stable_partition(precisions.begin(), precisions.end(), [](const std::string& p) { return p == "fp32"; });
  const auto device = pick_device(args["device"].as<std::string>());
  configure_cuda_math(args.count("tf32") > 0);

  const auto opened = experiment::open_checkpoint_on_sequence(
      args["checkpoint"].as<std::string>(), args["dataset"].as<std::string>(), args["root"].as<std::string>(),
      args["sequence"].as<std::string>(), /*dense_ground_truth=*/false, iterations);
  auto network = opened.network;
  network->to(device);
  const auto& sequence = opened.sequence;
  const auto& pairs = *opened.pairs;
  const int64_t height = opened.height, width = opened.width;
  const size_t count = pairs_asked == 0 ? pairs.size() : std::min<size_t>(pairs_asked, pairs.size());
  if (count < 1) throw InputError(sequence->name() + ": expected at least 1 frame pair, got none");

  // Ground truth per pair (pairs without a pose are left out of the ground-truth errors).
  Poses truth;
  std::vector<bool> has_truth, all(count, true);
  for (size_t k = 0; k < count; ++k) {
    const auto batch = dataset::collate({pairs.get(k, 0)});
    const auto T = batch.T_next_cur.to(torch::kFloat64);  // [1, 4, 4]
    truth.R.push_back(T.narrow(1, 0, 3).narrow(2, 0, 3));
    truth.t.push_back(T.narrow(1, 0, 3).select(2, 3));
    has_truth.push_back(batch.pose_valid.all().item<bool>());
  }
  const auto with_truth = static_cast<size_t>(std::count(has_truth.begin(), has_truth.end(), true));
  std::printf("sfvo_bench precision: LibTorch %s, %s, TF32 %s, %s, %zu pairs (%zu with ground truth) at %ldx%ld, "
              "K = %d\n", compat::torch_version().c_str(), device.str().c_str(), args.count("tf32") ? "on" : "off",
              sequence->name().c_str(), count, with_truth, static_cast<long>(width), static_cast<long>(height),
              network->solver()->options().iterations);
  // gt: rmse against ground truth; d: the difference from the fp32 run's pose of the same pair.
  std::printf("%-5s %9s  %11s %11s  %11s %11s %12s %12s  %9s%s\n", "prec", "ms/pair", "gt t [m]", "gt R [deg]",
              "d t max [m]", "d t rmse", "d R max [deg]", "d R rmse", "invalid", device.is_cuda() ? "   peak MiB" : "");

  torch::NoGradGuard no_grad;
  Poses reference;  // the fp32 run's
  for (const auto& precision : precisions) {
    if (precision != "fp32" && !device.is_cuda()) {
      std::printf("%-5s skipped: autocast is CUDA only\n", precision.c_str());
      continue;
    }
    Poses poses;
    std::vector<double> ms;
    int invalid = 0;
    reset_peak_memory(device);
    torch::Tensor R_previous, t_previous;  // this run's previous estimate, the warm start
    for (size_t k = 0; k < count; ++k) {
      const auto batch = dataset::collate({pairs.get(k, 0)});
      auto inputs = experiment::network_inputs(batch);
      for (auto* tensor : {&inputs.left_t, &inputs.right_t, &inputs.left_t1, &inputs.right_t1, &inputs.intrinsics,
                           &inputs.baseline_m}) {
        *tensor = tensor->to(device);
      }
      inputs.R_init = R_previous;
      inputs.t_init = t_previous;
      model::SfvoOutput out;
      Stopwatch watch(device);
      with_precision(precision, [&] { out = network->forward(inputs); });
      ms.push_back(watch.elapsed_s() * 1e3);
      R_previous = out.pose.R_next_cur;
      t_previous = out.pose.t_next_cur;
      invalid += out.pose.valid.all().item<bool>() ? 0 : 1;
      poses.R.push_back(R_previous.to(torch::kCPU, torch::kFloat64));
      poses.t.push_back(t_previous.to(torch::kCPU, torch::kFloat64));
    }
    const auto gt = compare(truth, poses, has_truth);
    std::printf("%-5s %9.1f  %11.4f %11.4f  ", precision.c_str(), median(ms), gt.t_rmse, gt.R_rmse);
    if (precision == "fp32" || reference.R.empty()) {
      std::printf("%11s %11s %12s %12s", "-", "-", "-", "-");
    } else {
      const auto d = compare(reference, poses, all);
      std::printf("%11.3g %11.3g %12.3g %12.3g", d.t_max, d.t_rmse, d.R_max, d.R_rmse);
    }
    std::printf("  %4d/%-4zu", invalid, count);
    if (device.is_cuda()) std::printf("  %9.1f", peak_memory_mib(device));
    std::printf("\n");
    std::fflush(stdout);
    if (precision == "fp32") reference = poses;
  }
  return 0;
}

}  // namespace sfvo::bench
