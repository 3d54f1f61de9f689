#include "sfvo/pipeline/inference_job.h"

#include <cstdio>

#include "sfvo/core/cuda_math.h"
#include "sfvo/core/error.h"
#include "sfvo/dataset/open_sequence.h"
#include "sfvo/dataset/sequence_check.h"
#include "sfvo/pipeline/model_file.h"

namespace sfvo::pipeline {

InferenceReport run_inference(InferenceJob job) {
  if (job.device != "cpu" && job.device != "cuda") throw InputError("--device: expected cpu or cuda, got " + job.device);
  job.source.device = torch::Device(job.device);
  check_correspondence_choice(job.correspondence, job.source);
  const bool cuda = job.device == "cuda";
  if (cuda && !torch::cuda::is_available()) {
    throw InputError("--device: expected cpu (no CUDA device is visible to this LibTorch), got cuda");
  }
  if (job.cpu_threads < 0) throw InputError("--cpu-threads: expected 0 or more, got " + std::to_string(job.cpu_threads));
  if (cuda) configure_cuda_math(job.tf32, job.cudnn_autotune);
  // With the network on the GPU the host's tensors are small (decoded frames, the correspondences
  // for health and covariance) and a read-ahead thread runs beside the loop: a team of threads per
  // operator costs more than it computes. On the 16-core GPU machine one thread took a frame from
  // 55.8 to 21.0 ms (loading 32.9 to 9.5 ms, health 12.0 to 0.8 ms; docs/benchmarks.md).
  if (job.cpu_threads > 0) {
    torch::set_num_threads(job.cpu_threads);
  } else if (cuda) {
    torch::set_num_threads(1);
  }
  std::optional<SfvoModelFile> model;
  if (job.correspondence == "model") {
    if (job.model_path.empty()) throw InputError("usage: expected --model, got none (see --help)");
    model = load_sfvo_model(job.model_path, job.source.device);
    // An exported model solves inside with the mode it was trained with; the covariance and the
    // residual then use that mode's weights.
    job.odometry.solver.mode = model->solver_mode;
  } else if (!job.model_path.empty()) {
    check_sfvo_model(job.model_path);
  }
  const bool kitti_dataset = job.dataset.rfind("kitti", 0) == 0;
  job.run.format = eval::parse_trajectory_format(job.format == "auto" ? (kitti_dataset ? "kitti" : "tum") : job.format,
                                                 "--format");
  // The synthetic ground truth belongs to KITTI's colour camera 2; the plain "kitti" kind opens gray.
  const std::string kind = job.correspondence == "gt" && job.dataset == "kitti" ? "kitti-color" : job.dataset;
  const auto sequence = dataset::open_sequence(kind, job.root, job.sequence, job.rig);
  // Swapped or unrectified cameras and a baseline in millimetres make a wrong trajectory, not an
  // error: say so before the run (sfvo_check_data looks at the whole sequence).
  for (const auto& line : dataset::check_stereo_calibration(*sequence).messages()) {
    std::fprintf(stderr, "sfvo_infer: warning: %s\n", line.c_str());
  }
  Odometry odometry(job.odometry, make_correspondence_source(job.correspondence, model, job.source));

  InferenceReport report;
  report.sequence_name = sequence->name();
  // The first pair peaked at 4.8 GB in float32 at 480x640 on an H100 (session 28; 137-275 MiB
  // after it), and the caching allocator would keep that reserved for the whole run: hand it
  // back, and report the warm-up apart. cuDNN's autotuner, which tries each convolution's
  // algorithms with their workspaces, is the suspect (--no-cudnn-autotune to tell).
  if (cuda) {
    job.run.after_first_pair = [&] {
      report.warm_up_memory = cuda_memory_peaks(job.source.device);
      reset_cuda_memory_peaks(job.source.device);
    };
  }
  report.summary = run_sequence(*sequence, odometry, job.run);
  if (cuda) report.memory = cuda_memory_peaks(job.source.device);
  return report;
}

}  // namespace sfvo::pipeline
