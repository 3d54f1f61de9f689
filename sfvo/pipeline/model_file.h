#pragma once

#include <torch/script.h>

#include <cstdint>
#include <optional>
#include <string>

#include "sfvo/pipeline/network_correspondences.h"
#include "sfvo/solver/pnp_options.h"

namespace sfvo::pipeline {

/// The format version of exported SFVO TorchScript models that this build reads.
constexpr int64_t kSfvoFormatVersion = 1;

/// Opens a TorchScript file and checks that it is an SFVO model of a version this build reads
/// (the integer attribute `sfvo_format_version`); returns that version.
/// Throws InputError naming the file when it is missing, not a TorchScript archive, has no
/// sfvo_format_version attribute (not an SFVO model), or has another version.
int64_t check_sfvo_model(const std::string& path);

/// An exported SFVO model (sfvo/deploy/export.h) and what it records.
struct SfvoModelFile {
  torch::jit::Module module;
  int64_t input_height = 0;
  int64_t input_width = 0;
  int64_t size_divisor = 0;
  PnpMode solver_mode = PnpMode::kDecoupled;
  int64_t solver_iterations = 0;
  double min_disparity = 0.0;
  std::string config_json;  ///< the resolved config of the run it came from
  std::string device;       ///< "cpu" or "cuda": where it was traced, and so where it runs
  /// "float32", or "float16" where it was traced on CUDA with TF32 allowed: the trace then runs its
  /// float32 attention in the float16 kernels whatever the runtime's TF32 setting (exports before
  /// the attribute: float32).
  std::string attention_dtype = "float32";
  /// "float32", or "bfloat16" / "float16" for a mixed-precision export (sfvo_export --precision:
  /// CUDA autocast traced in; exports before the attribute: float32).
  std::string precision = "float32";
  /// "libtorch", or "sfvo" where the export calls the fused norms as sfvo:: operators
  /// (sfvo_export --norm-kernels; exports before the attribute: libtorch).
  std::string norm_kernels = "libtorch";
  /// The traced solver's options, where the export has pair_problem and records them all (exports
  /// before it do not): the runtime then solves pair_problem's correspondences itself, with the
  /// fused CUDA kernel on CUDA (solver implementation auto).
  std::optional<PnpOptions> solver;
};

/// Loads an exported model onto `device` after check_sfvo_model's checks, and reads its attributes.
/// Throws InputError naming the file and the attribute that is missing or of the wrong type, when
/// the model was exported for another device type, or when its attention is float16 and TF32 is
/// off (configure_cuda_math(false): strict float32 asked for).
SfvoModelFile load_sfvo_model(const std::string& path, const torch::Device& device);

/// The model as the odometry's network: its `stereo` method per frame, and per frame pair its
/// `pair_problem` method solved by PnpSolver with SfvoModelFile::solver (or, for an export without
/// it, its `pair` method, solver traced in): correspondences, confidence and the PnP warm-started
/// from the odometry's previous motion. Where the export has `frame` and `frame_pair_problem`
/// (and records the solver), those take their place: each frame's flow CNN features are then
/// computed once, with its stereo, and carried in StereoState::flow_features.
std::shared_ptr<CorrespondenceNetwork> torchscript_network(SfvoModelFile model);

}  // namespace sfvo::pipeline
