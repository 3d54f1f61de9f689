#pragma once

#include <torch/torch.h>

#include <cstdint>

#include "sfvo/model/unimatch/size_keyed_cache.h"

namespace sfvo::model {

/// Hyper-parameters of the confidence estimator (paper §III-C).
struct ConfidenceHeadOptions {
  /// Token width of the fused features and of every transformer layer.
  int64_t d_model = 128;
  int64_t num_heads = 4;
  /// Paper: 3 encoder and 3 decoder layers.
  int64_t encoder_layers = 3;
  int64_t decoder_layers = 3;
  /// Hidden width of each layer's feed-forward block.
  int64_t ffn_dim = 256;
  /// The logits get +α·clamp(log Z − median log Z) for rotation and −α·(...) for translation: far
  /// points weigh on rotation and near ones on translation from the first step. Alg. 1 diverges
  /// without such a split (docs/solver.md), so training would otherwise start from a diverging
  /// solver. α starts here and is learned; 0 switches the prior off.
  double depth_prior_scale = 4.0;
  /// |log Z − median log Z| is clamped to this before scaling.
  double depth_prior_clamp = 2.0;

  /// Throws std::invalid_argument naming every field that violates its rule.
  void validate() const;
};

/// The per-pixel evidence of one frame that the head fuses: UniMatch's transformer features of the
/// frame's left image from the stereo and the flow model, and the correspondence fields.
/// Shapes: features [B, C, h, w]; flow [B, 2, h, w] (1/8 pixels); disparity [B, 1, h, w] (1/8 pixels);
/// log_depth [B, 1, h, w] (log metres, 0 where invalid); valid [B, 1, h, w] float 0/1.
struct FrameEvidence {
  torch::Tensor stereo_features;
  torch::Tensor flow_features;
  torch::Tensor flow;
  torch::Tensor disparity;
  torch::Tensor log_depth;
  torch::Tensor valid;
};

/// The four confidence maps W^r_f, W^t_f, W^r_b, W^t_b in (0, 1). Coupled mode has one map per
/// direction: `rotation_*` is then the shared weight and `translation_*` is undefined.
/// `log_*` are the maps' logs, taken from the logits (log_sigmoid): finite, and with their gradient,
/// where a saturated map has underflowed to 0 (loss.reference_form = "log_weight" reads them).
/// Shapes: [B, 1, h, w].
struct ConfidenceMaps {
  torch::Tensor rotation_forward, translation_forward;
  torch::Tensor rotation_backward, translation_backward;
  torch::Tensor log_rotation_forward, log_translation_forward;
  torch::Tensor log_rotation_backward, log_translation_backward;
};

/// One pre-norm transformer layer: multi-head self-attention, optional cross-attention to a memory,
/// feed-forward. Keys: self_attn_{q,k,v,out}, norm1, [cross_attn_{q,k,v,out}, norm2], ffn.0, ffn.2, norm3.
class AttentionLayerImpl : public torch::nn::Module {
 public:
  AttentionLayerImpl(int64_t d_model, int64_t num_heads, int64_t ffn_dim, bool cross_attention);

  /// Shapes: tokens [B, L, C], memory [B, M, C] (undefined without cross-attention) -> [B, L, C].
  torch::Tensor forward(const torch::Tensor& tokens, const torch::Tensor& memory = {});

 private:
  torch::Tensor attend(const torch::Tensor& queries, const torch::Tensor& keys, torch::nn::Linear& q,
                       torch::nn::Linear& k, torch::nn::Linear& v, torch::nn::Linear& out);

  int64_t num_heads_;
  bool cross_;
  torch::nn::Linear self_attn_q{nullptr}, self_attn_k{nullptr}, self_attn_v{nullptr}, self_attn_out{nullptr};
  torch::nn::Linear cross_attn_q{nullptr}, cross_attn_k{nullptr}, cross_attn_v{nullptr}, cross_attn_out{nullptr};
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr}, norm3{nullptr};
  torch::nn::Sequential ffn{nullptr};
};
TORCH_MODULE(AttentionLayer);

/// The confidence estimator: the fused evidence of frame t passes 3 encoder layers (self-attention)
/// and gives the forward maps; the evidence of frame t+1 passes 3 decoder layers (self-attention,
/// then cross-attention to the encoder's output) and gives the backward maps. The backward
/// correspondences start on frame t+1's pixels and land in frame t, so each decoder token asks the
/// frame-t tokens whether its match agrees with theirs (docs/architecture.md). A sigmoid makes the
/// maps. Keys: fuse.*, encoder.N.*, decoder.N.*, forward_out, backward_out, depth_prior_scale.
class ConfidenceHeadImpl : public torch::nn::Module {
 public:
  /// `stereo_channels`, `flow_channels`: widths of the UniMatch features; `maps_per_direction` 2
  /// (decoupled: rotation, translation) or 1 (coupled).
  ConfidenceHeadImpl(const ConfidenceHeadOptions& options, int64_t stereo_channels, int64_t flow_channels,
                     int64_t maps_per_direction);

  /// Shapes: see FrameEvidence (frame t, frame t+1 of one size) -> ConfidenceMaps [B, 1, h, w].
  ConfidenceMaps forward(const FrameEvidence& frame_t, const FrameEvidence& frame_t1);

  const ConfidenceHeadOptions& options() const { return options_; }

 private:
  torch::Tensor tokens_of(const FrameEvidence& frame);  // [B, h*w, d_model]
  /// The sine encoding of an h x w map, [d_model, h, w], computed once per size and device.
  torch::Tensor position_encoding(int64_t h, int64_t w, const torch::Device& device);
  /// +α·clamp(log Z − median) per pixel of one frame, 0 where invalid. Shapes: [B, 1, h, w] -> [B, h*w].
  torch::Tensor depth_prior(const FrameEvidence& frame) const;

  ConfidenceHeadOptions options_;
  int64_t maps_;
  unimatch::SizeKeyedCache position_cache_;
  torch::nn::Sequential fuse{nullptr};
  torch::nn::ModuleList encoder{nullptr}, decoder{nullptr};
  torch::nn::Linear forward_out{nullptr}, backward_out{nullptr};
  torch::Tensor depth_prior_scale;
};
TORCH_MODULE(ConfidenceHead);

}  // namespace sfvo::model
