#pragma once

#include <atomic>
#include <optional>
#include <string>

#include "sfvo/core/cuda_memory.h"
#include "sfvo/pipeline/make_correspondence_source.h"
#include "sfvo/pipeline/odometry.h"
#include "sfvo/pipeline/run_sequence.h"

namespace sfvo::pipeline {

/// Everything one offline odometry run needs, as sfvo_infer's flags give it.
struct InferenceJob {
  std::string correspondence = "model";  ///< model, classic or gt
  std::string model_path;                ///< required with model; checked (not loaded) otherwise
  std::string dataset = "kitti";         ///< open_sequence's kind; gt on "kitti" opens kitti-color
  std::string root, sequence, rig;
  std::string device = "cpu";  ///< cpu or cuda; `source.device` is set from it
  bool tf32 = true;            ///< cuda: TensorFloat-32 matrix products and convolutions
  bool cudnn_autotune = true;  ///< cuda: time each convolution's algorithms on the first pair
  int cpu_threads = 0;         ///< 0: one with cuda, LibTorch's default with cpu
  std::string format = "auto";  ///< kitti, tum or auto (kitti for KITTI kinds, tum otherwise)
  CorrespondenceSourceSettings source;
  OdometryOptions odometry;  ///< an exported model's solver mode replaces odometry.solver.mode
  RunOptions run;            ///< run.format is set from `format`
};

struct InferenceReport {
  std::string sequence_name;
  RunSummary summary;
  /// cuda: the first pair's peaks (model load, CUDA graph captures, cuDNN's autotuning), handed back
  /// after it, and the steady state's after it (or the whole run's when no pair ran).
  std::optional<CudaMemoryPeaks> warm_up_memory, memory;
};

/// Checks the job's choices before anything is loaded (InputError naming the flag), prepares the
/// process for the device, loads the model, opens the sequence (warning on stderr about a stereo
/// calibration that looks wrong) and runs it with run_sequence.
InferenceReport run_inference(InferenceJob job);

}  // namespace sfvo::pipeline
