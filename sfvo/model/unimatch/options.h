#pragma once

#include <cstdint>
#include <string>

namespace sfvo::unimatch {

/// Which correspondence the network predicts; it selects the attention and matching branches.
enum class Task {
  kFlow,    ///< 2-D optical flow: swin self/cross attention, 2-D global matching.
  kStereo,  ///< rectified-stereo disparity: swin self attention, 1-D cross attention along rows.
};

/// "flow" or "stereo".
std::string to_string(Task task);

/// Parses "flow" or "stereo"; throws InputError naming the allowed values otherwise.
Task task_from_string(const std::string& name);

/// Hyper-parameters of the UniMatch scale-1 model (GMFlow-scale1 / GMStereo-scale1 of the model zoo).
/// The defaults are those of the released checkpoints.
struct UniMatchOptions {
  Task task = Task::kFlow;
  int64_t feature_channels = 128;
  int64_t num_transformer_layers = 6;
  int64_t ffn_dim_expansion = 4;
  int64_t num_head = 1;
  /// Windows per side of the split-window attention (1 = global attention).
  int64_t attn_splits = 2;
  /// The CNN encoder's stride; the convex upsampler predicts this many sub-pixels per side.
  int64_t upsample_factor = 8;
  /// Builds the convex upsampler (the `upsampler.*` keys); without it only 1/8 outputs exist.
  bool with_upsampler = true;

  /// Image sizes must be multiples of this: 1/8 resolution split into attn_splits windows.
  int64_t size_divisor() const { return upsample_factor * attn_splits; }

  /// Throws InputError listing every violated rule, each field named after key_prefix
  /// ("UniMatchOptions.num_head = 2 violates == 1"; the config passes "model.flow." and so on).
  void validate(const std::string& key_prefix = "UniMatchOptions.") const;
};

}  // namespace sfvo::unimatch
