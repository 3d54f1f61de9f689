// sfvo_infer: runs stereo visual odometry over a KITTI, EuRoC or rig sequence and writes the
// left-camera trajectory (KITTI or TUM format), with per-frame timings, health and covariances.
#include <cxxopts.hpp>
#include <torch/torch.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <optional>

#include "sfvo/core/cli_main.h"
#include "sfvo/core/cuda_math.h"
#include "sfvo/core/cuda_memory.h"
#include "sfvo/core/error.h"
#include "sfvo/dataset/open_sequence.h"
#include "sfvo/dataset/sequence_check.h"
#include "sfvo/pipeline/make_correspondence_source.h"
#include "sfvo/pipeline/model_file.h"
#include "sfvo/pipeline/run_sequence.h"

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
    const std::string mode = args["correspondence"].as<std::string>();
    const std::string device = args["device"].as<std::string>();
    if (device != "cpu" && device != "cuda") throw sfvo::InputError("--device: expected cpu or cuda, got " + device);
    sfvo::pipeline::CorrespondenceSourceSettings source;
    source.device = torch::Device(device);
    source.cuda_graph = args.count("cuda-graph") > 0;
    source.classic_scale = args["scale"].as<double>();
    source.max_points = args["max-points"].as<int64_t>();
    source.check_flow_consistency = args.count("flow-consistency") > 0;
    source.flow_consistency.alpha1 = args["flow-consistency-alpha1"].as<double>();
    source.flow_consistency.alpha2 = args["flow-consistency-alpha2"].as<double>();
    sfvo::pipeline::check_correspondence_choice(mode, source);
    if (device == "cuda" && !torch::cuda::is_available()) {
      throw sfvo::InputError("--device: expected cpu (no CUDA device is visible to this LibTorch), got cuda");
    }
    if (device == "cuda") sfvo::configure_cuda_math(!args.count("no-tf32"), !args.count("no-cudnn-autotune"));
    const int cpu_threads = args["cpu-threads"].as<int>();
    if (cpu_threads < 0) throw sfvo::InputError("--cpu-threads: expected 0 or more, got " + std::to_string(cpu_threads));
    // With the network on the GPU the host's tensors are small (decoded frames, the correspondences
    // for health and covariance) and a read-ahead thread runs beside the loop: a team of threads per
    // operator costs more than it computes. On the 16-core GPU machine one thread took a frame from
    // 55.8 to 21.0 ms (loading 32.9 to 9.5 ms, health 12.0 to 0.8 ms; docs/benchmarks.md).
    if (cpu_threads > 0) {
      torch::set_num_threads(cpu_threads);
    } else if (device == "cuda") {
      torch::set_num_threads(1);
    }
    std::optional<sfvo::pipeline::SfvoModelFile> model;
    if (mode == "model") {
      model = sfvo::pipeline::load_sfvo_model(required(args, "model"), torch::Device(device));
    } else if (args.count("model")) {
      sfvo::pipeline::check_sfvo_model(args["model"].as<std::string>());
    }
    sfvo::pipeline::RunOptions run;
    run.trajectory_path = required(args, "out");
    const std::string format = args["format"].as<std::string>();
    const bool kitti_dataset = args["dataset"].as<std::string>().rfind("kitti", 0) == 0;
    run.format = sfvo::eval::parse_trajectory_format(format == "auto" ? (kitti_dataset ? "kitti" : "tum") : format,
                                                     "--format");
    run.max_frames = args["max-frames"].as<size_t>();
    run.timing_path = args["timing"].as<std::string>();
    run.covariance_path = args["covariance"].as<std::string>();
    run.health_path = args["health"].as<std::string>();
    run.confidence_dir = args["save-confidence"].as<std::string>();
    run.ground_truth_path = args["save-ground-truth"].as<std::string>();
    run.progress = !args.count("no-progress");
    run.stop = &g_stop;

    sfvo::pipeline::OdometryOptions odometry_options;
    odometry_options.solver.mode = sfvo::pnp_mode_from_string(args["solver"].as<std::string>());
    // An exported model solves inside with the mode it was trained with; the covariance and the
    // residual then use that mode's weights.
    if (model) odometry_options.solver.mode = model->solver_mode;
    odometry_options.solver.iterations = args["iterations"].as<int>();
    odometry_options.min_weight_mass = args["min-weight-mass"].as<double>();
    odometry_options.min_flow_consistency = args["min-flow-consistency"].as<double>();
    odometry_options.covariance = !run.covariance_path.empty();
    odometry_options.check_warm_start = !args.count("no-warm-start-check");
    // The synthetic ground truth belongs to KITTI's colour camera 2; the plain "kitti" kind opens gray.
    std::string kind = args["dataset"].as<std::string>();
    if (mode == "gt" && kind == "kitti") kind = "kitti-color";
    const auto sequence = sfvo::dataset::open_sequence(kind, args.count("root") ? args["root"].as<std::string>() : "",
                                                       args["sequence"].as<std::string>(), args["rig"].as<std::string>());
    // Swapped or unrectified cameras and a baseline in millimetres make a wrong trajectory, not an
    // error: say so before the run (sfvo_check_data looks at the whole sequence).
    for (const auto& line : sfvo::dataset::check_stereo_calibration(*sequence).messages()) {
      std::fprintf(stderr, "sfvo_infer: warning: %s\n", line.c_str());
    }
    sfvo::pipeline::Odometry odometry(odometry_options, sfvo::pipeline::make_correspondence_source(mode, model, source));

    // The first pair peaked at 4.8 GB in float32 at 480x640 on an H100 (session 28; 137-275 MiB
    // after it), and the caching allocator would keep that reserved for the whole run: hand it
    // back, and report the warm-up apart. cuDNN's autotuner, which tries each convolution's
    // algorithms with their workspaces, is the suspect (--no-cudnn-autotune to tell).
    std::optional<sfvo::CudaMemoryPeaks> warm_up_peaks;
    if (device == "cuda") {
      run.after_first_pair = [&] {
        warm_up_peaks = sfvo::cuda_memory_peaks(source.device);
        sfvo::reset_cuda_memory_peaks(source.device);
      };
    }
    std::signal(SIGINT, request_stop);
    std::signal(SIGTERM, request_stop);
    const auto summary = sfvo::pipeline::run_sequence(*sequence, odometry, run);
    std::printf("sfvo_infer: %s: %s -> %s\n", sequence->name().c_str(), sfvo::pipeline::to_string(summary).c_str(),
                run.trajectory_path.c_str());
    if (warm_up_peaks) {
      const auto steady = sfvo::cuda_memory_peaks(source.device);
      std::printf("sfvo_infer: peak GPU memory after the first frame pair %.1f MiB in tensors, %.1f MiB reserved by "
                  "LibTorch; the first pair (model, CUDA graph captures, cuDNN's autotuning) %.1f MiB in tensors, "
                  "%.1f MiB reserved, handed back after it\n",
                  steady.allocated_mib, steady.reserved_mib, warm_up_peaks->allocated_mib, warm_up_peaks->reserved_mib);
    } else if (device == "cuda") {  // no frame pair ran
      const auto peaks = sfvo::cuda_memory_peaks(source.device);
      std::printf("sfvo_infer: peak GPU memory %.1f MiB in tensors, %.1f MiB reserved by LibTorch\n", peaks.allocated_mib,
                  peaks.reserved_mib);
    }
    if (summary.frames > 1 && summary.healthy_frames == 0) {
      std::fprintf(stderr,
                   "sfvo_infer: warning: no frame pair gave a usable motion, so every pose is the first one; "
                   "--health writes each pair's state\n");
    }
    return summary.interrupted ? 130 : 0;
  });
}
