#pragma once

#include <torch/torch.h>

#include <optional>

#include "sfvo/model/unimatch/backbone.h"
#include "sfvo/model/unimatch/options.h"
#include "sfvo/model/unimatch/propagation.h"
#include "sfvo/model/unimatch/size_keyed_cache.h"
#include "sfvo/model/unimatch/transformer.h"

namespace sfvo::unimatch {

/// What a forward pass computes beyond the propagated 1/8 output.
struct MatchRequest {
  /// Flow only: forward (0 -> 1) and backward (1 -> 0) flow in one pass, stacked on the batch axis.
  bool bidirectional = false;
  /// Run the convex upsampler (needs UniMatchOptions::with_upsampler).
  bool full_resolution = true;
  /// The task of this pass when not the model's own: a unified model (one set of weights, as
  /// UniMatch trains it) matches both stereo and flow, only the attention and matching differ.
  std::optional<Task> task;
  /// image0's backbone features from an earlier pass (optional; backbone_features() of it):
  /// the backbone then runs on image1 alone. Over a sequence, frame t+1's image1 is the next
  /// pair's image0. Shapes: [B, C, h, w].
  torch::Tensor image0_features;
  /// image1's, likewise (optional): with both given the backbone does not run (a runner that
  /// computes each frame's features once, with its stereo).
  torch::Tensor image1_features;
};

/// The stages of one UniMatch forward pass. B' = 2B for bidirectional flow (forward first), else B.
/// D = 2 for flow (x, y), 1 for disparity (positive: x_left - x_right).
struct MatchOutput {
  torch::Tensor backbone_features;  ///< [2B, C, h, w] CNN features, image0's then image1's
  torch::Tensor feature0;           ///< [B, C, h, w] transformer features of image0 (confidence head input)
  torch::Tensor feature1;           ///< [B, C, h, w] transformer features of image1
  torch::Tensor matching;           ///< [B', D, h, w] global-matching output, 1/8-resolution pixels
  torch::Tensor propagated;         ///< [B', D, h, w] after self-attention propagation, 1/8-resolution pixels
  torch::Tensor full_res;           ///< [B', D, H, W] convex-upsampled, full-resolution pixels (if requested)
};

/// UniMatch scale-1 (GMFlow-scale1 / GMStereo-scale1) with the official parameter names, so an
/// official state dict loads 1:1. Keys: backbone, transformer, feature_flow_attn, upsampler.
class UniMatchImpl : public torch::nn::Module {
 public:
  explicit UniMatchImpl(const UniMatchOptions& options);

  /// Flow: images in [0, 255] (normalised inside, as upstream). Stereo: rectified left/right
  /// images already normalised with normalize_imagenet (as upstream's data loaders do).
  /// Shapes: image0, image1 [B, 3, H, W] float, H and W multiples of options().size_divisor().
  MatchOutput forward(const torch::Tensor& image0, const torch::Tensor& image1, const MatchRequest& request = {});

  /// The backbone's features of `image` as forward() computes them for `task` (the model's own
  /// when unset): the input of MatchRequest::image0_features. Images as forward() takes them.
  /// Shapes: [B, 3, H, W] -> [B, C, H/8, W/8].
  torch::Tensor backbone_features(const torch::Tensor& image, std::optional<Task> task = {});

  const UniMatchOptions& options() const { return options_; }

 private:
  torch::Tensor position_encoding(int64_t h, int64_t w, const torch::Device& device);

  UniMatchOptions options_;
  CNNEncoder backbone{nullptr};
  FeatureTransformer transformer{nullptr};
  SelfAttnPropagation feature_flow_attn{nullptr};
  torch::nn::Sequential upsampler{nullptr};
  SizeKeyedCache position_cache_;
};
TORCH_MODULE(UniMatch);

/// ImageNet normalisation (x / 255 - mean) / std that the official code applies to images in
/// [0, 255]: inside the flow model, before the stereo model. Shapes: [B, 3, H, W] -> same, float32.
torch::Tensor normalize_imagenet(const torch::Tensor& image);

}  // namespace sfvo::unimatch
