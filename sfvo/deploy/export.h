#pragma once

#include <torch/script.h>
#include <torch/torch.h>

#include <cstdint>
#include <string>

#include "sfvo/model/sfvo_network.h"

namespace sfvo::deploy {

/// The format of exported models: attribute `sfvo_format_version` (pipeline::kSfvoFormatVersion).
constexpr int64_t kExportFormatVersion = 1;

/// The arithmetic an export records. Mixed precision is CUDA autocast traced in: the graph holds
/// autocast's casts, so the model computes in 16 bits wherever autocast would (and the geometry,
/// the confidence head's sigmoid and the solver in float32) without autocast at run time.
enum class ExportPrecision { kFloat32, kBFloat16, kFloat16 };

/// "fp32", "bf16" or "fp16". Throws std::invalid_argument naming the text.
ExportPrecision export_precision_from_string(const std::string& text);
/// "float32", "bfloat16" or "float16": the exported attribute `precision`.
std::string to_string(ExportPrecision precision);

/// What an export fixes besides the weights.
struct ExportOptions {
  /// The input size (multiples of the network's size divisor): the trace fixes every shape.
  int64_t height = 0;
  int64_t width = 0;
  /// The resolved experiment config (JSON text), stored as attribute `sfvo_config`.
  std::string config_json;
  /// Store the float weights as fp16 (half the file); the model still computes in fp32.
  bool half_weights = false;
  /// kBFloat16 and kFloat16 need the network on CUDA (export_network throws otherwise).
  ExportPrecision precision = ExportPrecision::kFloat32;
  /// Record the backbone's instance norms and the transformers' layer norms as the sfvo::
  /// operators of unimatch/norm_operators.h, so that the fused CUDA kernels run in the export.
  /// Such a model loads only where this library is linked (sfvo_infer, not plain LibTorch or
  /// Python); without it the export holds LibTorch's layers and runs anywhere.
  bool norm_kernels = false;
  /// Throws std::invalid_argument naming the field.
  void validate(int64_t size_divisor) const;
};

/// The whole inference pass of the network — UniMatch stereo and flow, the dense correspondences,
/// the confidence head and the PnP warm-started from an input motion — traced into a TorchScript
/// module, from C++. The parameters and buffers become the module's attributes (named with "__"
/// for "."), not constants.
///
/// forward(left_t, right_t, left_t1, right_t1 [1, 3, H, W] float RGB 0..255, intrinsics [1, 4] at
/// (H, W), baseline_m [1], R_init [1, 3, 3], t_init [1, 3]) returns the tuple
/// (R [1, 3, 3], t [1, 3], valid [1] bool, disparity_t, disparity_t1 [1, 1, h, w], flow_forward,
///  flow_backward [1, 2, h, w], intrinsics_eighth [1, 4], rotation_forward, translation_forward,
///  rotation_backward, translation_backward [1, 1, h, w]), (h, w) = (H/8, W/8); a coupled model
/// repeats its one map per direction as the translation maps.
/// Two more methods split the pass so that a sequence runner matches each frame's stereo once:
/// stereo(left, right) -> (disparity [1, 1, h, w], features [1, C, h, w]) and
/// pair(left_t, left_t1, disparity_t, features_t, disparity_t1, features_t1, intrinsics, baseline_m,
/// R_init, t_init) -> the tuple of forward; pair of the stereo outputs equals forward.
/// pair_problem(the first eight arguments of pair) -> the fields of pair's tuple after valid
/// (entries 3-11 of it) followed by the bidirectional PnP problem: forward points [1, h*w, 3],
/// bearings [1, h*w, 3], valid [1, h*w] bool, then the same backward; the weights are the
/// confidence maps flattened. A runtime solves it itself (load_sfvo_model's solver options), as
/// `pair` does, but with the fused CUDA kernel, which a trace cannot record.
/// frame(left, right) -> (disparity, features, flow_features [1, C, h, w]): stereo's outputs and
/// the flow model's CNN features of the left image, and frame_pair_problem(left_t, left_t1,
/// disparity_t, features_t, flow_features_t, disparity_t1, features_t1, flow_features_t1,
/// intrinsics, baseline_m) -> pair_problem's tuple: a runner that calls `frame` once per frame
/// runs the flow backbone on one image per pair instead of two (the same result up to rounding).
/// Attributes: sfvo_format_version, input_height, input_width, size_divisor, solver_mode
/// ("decoupled" | "coupled"), solver_iterations, solver_min_correspondences,
/// solver_relative_damping, solver_rank_tolerance, solver_condition_tolerance, solver_wahba,
/// min_disparity, sfvo_config, device ("cpu" |
/// "cuda": the trace fixes the device of the tensors it creates, so export where it will run),
/// weights_dtype ("float32" | "float16"), precision (to_string(ExportPrecision)), norm_kernels
/// ("libtorch" | "sfvo": ExportOptions::norm_kernels). With half_weights every method reads each
/// weight through a cast to fp32, so any TorchScript loader runs the file as it is;
/// load_sfvo_model casts the weights back once, which makes those casts free.
/// The network is put in eval() mode and is left in it.
torch::jit::Module export_network(model::SfvoNetwork& network, const ExportOptions& options);

/// Builds the network of a training checkpoint (its resolved config's model and solver sections)
/// with its weights, or of an exported model (its sfvo_config and weights, float16 ones widened,
/// and its solver K), so that an export can be made again. `solver_iterations` > 0 replaces the
/// solver's K (inference is warm-started and needs fewer). `config_json` receives the resolved
/// config. Throws InputError naming the file.
model::SfvoNetwork network_from_checkpoint(const std::string& path, std::string* config_json = nullptr,
                                           int solver_iterations = 0);

/// The freshly initialised network of an experiment config file (torch seeded with training.seed),
/// as network_from_checkpoint returns a trained one: the untrained floor of a comparison.
/// Throws InputError naming the file.
model::SfvoNetwork untrained_network(const std::string& config_path, std::string* config_json = nullptr,
                                     int solver_iterations = 0);

/// (height, width) of the training samples in a resolved config (data.samples; 0 where the run kept
/// the sequences' size). Throws InputError for text that is not a config.
std::pair<int64_t, int64_t> trained_input_size(const std::string& config_json);

/// Writes the module atomically. Throws InputError naming the path.
void save_module(torch::jit::Module& module, const std::string& path);

}  // namespace sfvo::deploy
