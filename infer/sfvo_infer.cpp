// sfvo_infer: runs stereo visual odometry over a KITTI, EuRoC or rig sequence and writes the
// left-camera trajectory (KITTI or TUM format), with per-frame timings, health and covariances.
#include <cxxopts.hpp>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>

#include "sfvo/core/cli_main.h"
#include "sfvo/core/error.h"
#include "sfvo/pipeline/inference_job.h"

namespace {

std::atomic<bool> g_stop{false};
void request_stop(int) { g_stop = true; }

std::string required(const cxxopts::ParseResult& args, const std::string& flag) {
  if (!args.count(flag)) throw sfvo::InputError("usage: expected --" + flag + ", got none (see --help)");
  return args[flag].as<std::string>();
}

}  // namespace

int main(int argc, char** argv) {
  cxxopts::Options cli("sfvo_infer", "Stereo visual odometry over a sequence: writes the left-camera trajectory");
  cli.add_options()
      ("model", "TorchScript SFVO model (--correspondence model)", cxxopts::value<std::string>())
      ("correspondence", "model, classic (SGBM + DIS flow, no model) or gt (dataset ground truth)",
       cxxopts::value<std::string>()->default_value("model"))
      ("dataset", "kitti, euroc or rig", cxxopts::value<std::string>()->default_value("kitti"))
      ("root", "dataset root (KITTI: DIR/sequences/SS; EuRoC: DIR/SS/mav0)", cxxopts::value<std::string>())
      ("sequence", "sequence, e.g. 00 or MH_02_easy", cxxopts::value<std::string>()->default_value(""))
      ("rig", "rig JSON (--dataset rig)", cxxopts::value<std::string>()->default_value(""))
      ("out", "trajectory file to write", cxxopts::value<std::string>())
      ("format", "trajectory format: kitti, tum or auto (kitti for KITTI; tum, with the timestamps that pair "
                 "poses with EuRoC's 200 Hz ground truth, for EuRoC and rigs)",
       cxxopts::value<std::string>()->default_value("auto"))
      ("device", "cpu or cuda (the model's device)", cxxopts::value<std::string>()->default_value("cpu"))
      ("no-tf32", "cuda: strict float32 matrix products and convolutions (TensorFloat-32 is the default there)")
      ("cuda-graph", "cuda: replay the model's per-frame work from CUDA graphs (fixed input size)")
      ("no-cudnn-autotune", "cuda: cuDNN's heuristics choose each convolution's algorithm, instead of timing them "
                            "all on the first frame pair")
      ("cpu-threads", "threads of LibTorch's CPU operators (0: one with --device cuda, LibTorch's default with cpu)",
       cxxopts::value<int>()->default_value("0"))
      ("max-frames", "process at most N frames (0: all)", cxxopts::value<size_t>()->default_value("0"))
      ("solver", "decoupled (paper Alg. 1) or coupled (Gauss-Newton)", cxxopts::value<std::string>()->default_value("decoupled"))
      ("iterations", "solver iterations per frame (warm-started)", cxxopts::value<int>()->default_value("10"))
      ("flow-consistency", "model: zero the weights of pixels whose forward and backward flow disagree (the "
                           "forward-backward check; an extension beyond the paper)")
      ("flow-consistency-alpha1", "the check's tolerance as a share of the flows' squared lengths",
       cxxopts::value<double>()->default_value("0.01"))
      ("flow-consistency-alpha2", "the check's constant tolerance, squared pixels at 1/8",
       cxxopts::value<double>()->default_value("0.5"))
      ("no-warm-start-check", "keep the warm-started solution without also solving from the identity (one solve a frame fewer)")
      ("min-weight-mass", "a frame whose mean confidence is below this keeps the previous motion (0: never)",
       cxxopts::value<double>()->default_value("0.005"))
      ("min-flow-consistency", "model: a frame whose forward or backward flow is consistent on a smaller share "
                               "of pixels keeps the previous motion (0: never)",
       cxxopts::value<double>()->default_value("0"))
      ("scale", "classic: working resolution (0: auto, width <= 700 px)", cxxopts::value<double>()->default_value("0"))
      ("max-points", "classic and gt: correspondences per direction (0: all valid pixels)", cxxopts::value<int64_t>()->default_value("6000"))
      ("save-confidence", "folder for confidence overlays (PNG per frame)", cxxopts::value<std::string>()->default_value(""))
      ("timing", "per-frame stage timings (CSV)", cxxopts::value<std::string>()->default_value(""))
      ("covariance", "per-frame 6x6 pose covariance (21 upper-triangle values)", cxxopts::value<std::string>()->default_value(""))
      ("health", "per-frame tracking health (CSV)", cxxopts::value<std::string>()->default_value(""))
      ("save-ground-truth", "the sequence's ground truth of the same frames and camera, same format",
       cxxopts::value<std::string>()->default_value(""))
      ("no-progress", "no progress bar")
      ("h,help", "show this help");
  return sfvo::run_main<cxxopts::exceptions::exception>("sfvo_infer", [&]() -> int {
    const auto args = cli.parse(argc, argv);
    if (args.count("help")) {
      std::cout << cli.help() << "\n";
      return 0;
    }
    sfvo::pipeline::InferenceJob job;
    job.correspondence = args["correspondence"].as<std::string>();
    if (args.count("model")) job.model_path = args["model"].as<std::string>();
    job.dataset = args["dataset"].as<std::string>();
    if (args.count("root")) job.root = args["root"].as<std::string>();
    job.sequence = args["sequence"].as<std::string>();
    job.rig = args["rig"].as<std::string>();
    job.device = args["device"].as<std::string>();
    job.tf32 = !args.count("no-tf32");
    job.cudnn_autotune = !args.count("no-cudnn-autotune");
    job.cpu_threads = args["cpu-threads"].as<int>();
    job.format = args["format"].as<std::string>();
    job.source.cuda_graph = args.count("cuda-graph") > 0;
    job.source.classic_scale = args["scale"].as<double>();
    job.source.max_points = args["max-points"].as<int64_t>();
    job.source.check_flow_consistency = args.count("flow-consistency") > 0;
    job.source.flow_consistency.alpha1 = args["flow-consistency-alpha1"].as<double>();
    job.source.flow_consistency.alpha2 = args["flow-consistency-alpha2"].as<double>();
    job.odometry.solver.mode = sfvo::pnp_mode_from_string(args["solver"].as<std::string>());
    job.odometry.solver.iterations = args["iterations"].as<int>();
    job.odometry.min_weight_mass = args["min-weight-mass"].as<double>();
    job.odometry.min_flow_consistency = args["min-flow-consistency"].as<double>();
    job.odometry.check_warm_start = !args.count("no-warm-start-check");
    job.run.trajectory_path = required(args, "out");
    job.run.max_frames = args["max-frames"].as<size_t>();
    job.run.timing_path = args["timing"].as<std::string>();
    job.run.covariance_path = args["covariance"].as<std::string>();
    job.run.health_path = args["health"].as<std::string>();
    job.run.confidence_dir = args["save-confidence"].as<std::string>();
    job.run.ground_truth_path = args["save-ground-truth"].as<std::string>();
    job.run.progress = !args.count("no-progress");
    job.run.stop = &g_stop;
    job.odometry.covariance = !job.run.covariance_path.empty();
    std::signal(SIGINT, request_stop);
    std::signal(SIGTERM, request_stop);

    const auto report = sfvo::pipeline::run_inference(job);
    const auto& summary = report.summary;
    std::printf("sfvo_infer: %s: %s -> %s\n", report.sequence_name.c_str(), sfvo::pipeline::to_string(summary).c_str(),
                job.run.trajectory_path.c_str());
    if (report.warm_up_memory) {
      std::printf("sfvo_infer: peak GPU memory after the first frame pair %.1f MiB in tensors, %.1f MiB reserved by "
                  "LibTorch; the first pair (model, CUDA graph captures, cuDNN's autotuning) %.1f MiB in tensors, "
                  "%.1f MiB reserved, handed back after it\n",
                  report.memory->allocated_mib, report.memory->reserved_mib, report.warm_up_memory->allocated_mib,
                  report.warm_up_memory->reserved_mib);
    } else if (report.memory) {  // no frame pair ran
      std::printf("sfvo_infer: peak GPU memory %.1f MiB in tensors, %.1f MiB reserved by LibTorch\n",
                  report.memory->allocated_mib, report.memory->reserved_mib);
    }
    if (summary.frames > 1 && summary.healthy_frames == 0) {
      std::fprintf(stderr,
                   "sfvo_infer: warning: no frame pair gave a usable motion, so every pose is the first one; "
                   "--health writes each pair's state\n");
    }
    return summary.interrupted ? 130 : 0;
  });
}
