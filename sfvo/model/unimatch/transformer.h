#pragma once

#include <torch/torch.h>

#include <optional>

#include "sfvo/model/unimatch/attention.h"
#include "sfvo/model/unimatch/options.h"
#include "sfvo/model/unimatch/size_keyed_cache.h"

namespace sfvo::unimatch {

/// How one attention layer mixes tokens. Chosen explicitly by the caller (the official code picks
/// self vs cross attention for stereo by comparing the tensors, which misfires on identical images).
enum class AttentionKind {
  kFull2d,         ///< every token attends to every token of the target
  kSplitWindow2d,  ///< Swin split-window attention (optionally shifted), see WindowLayout
  kFull1d,         ///< each token attends to the target's tokens of the same row (stereo cross attention)
};

/// What a layer needs to know about the token grid.
struct AttentionSpec {
  AttentionKind kind = AttentionKind::kFull2d;
  WindowLayout layout;      ///< height/width always; splits/shift for kSplitWindow2d
  torch::Tensor shift_mask; ///< [K*K, Lw, Lw] when layout.shifted, else undefined
};

/// UniMatch's TransformerLayer: single-head attention, merge, LayerNorm and, unless no_ffn, an FFN
/// on [source, message]. Keys: q_proj, k_proj, v_proj, merge, norm1, mlp.0, mlp.2, norm2.
class TransformerLayerImpl : public torch::nn::Module {
 public:
  TransformerLayerImpl(int64_t d_model, bool no_ffn, int64_t ffn_dim_expansion);

  /// Shapes: source, target [B, H*W, C] -> [B, H*W, C]. An undefined target means self-attention.
  torch::Tensor forward(const torch::Tensor& source, const torch::Tensor& target, const AttentionSpec& spec);

 private:
  torch::Tensor attend(const torch::Tensor& source, const torch::Tensor& target, const AttentionSpec& spec);

  torch::nn::Linear q_proj{nullptr}, k_proj{nullptr}, v_proj{nullptr}, merge{nullptr};
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr};
  torch::nn::Sequential mlp{nullptr};
};
TORCH_MODULE(TransformerLayer);

/// Self-attention layer then cross-attention layer with FFN. Keys: self_attn, cross_attn_ffn.
class TransformerBlockImpl : public torch::nn::Module {
 public:
  TransformerBlockImpl(int64_t d_model, int64_t ffn_dim_expansion);

  /// Shapes: source, target [B, H*W, C] -> [B, H*W, C].
  torch::Tensor forward(const torch::Tensor& source, const torch::Tensor& target, const AttentionSpec& self_spec,
                        const AttentionSpec& cross_spec);

 private:
  TransformerLayer self_attn{nullptr}, cross_attn_ffn{nullptr};
};
TORCH_MODULE(TransformerBlock);

/// The 6-block feature transformer; both images' features are updated in one batch.
/// Flow: split-window self and cross attention; stereo: split-window self attention and full
/// 1-D cross attention along rows. Odd blocks shift their windows (Swin). Keys: layers.N.
class FeatureTransformerImpl : public torch::nn::Module {
 public:
  explicit FeatureTransformerImpl(const UniMatchOptions& options);

  struct Output {
    torch::Tensor feature0;  ///< [B, C, H, W]
    torch::Tensor feature1;  ///< [B, C, H, W]
  };

  /// Shapes: feature0, feature1 [B, C, H, W] (position encoding already added; H, W divisible by
  /// attn_splits) -> two [B, C, H, W]. `task` selects the cross attention (default: the options').
  Output forward(const torch::Tensor& feature0, const torch::Tensor& feature1, std::optional<Task> task = {});

 private:
  UniMatchOptions options_;
  torch::nn::ModuleList layers{nullptr};
  std::vector<TransformerBlock> blocks_;
  SizeKeyedCache mask_cache_;  // shift masks depend only on the grid size
};
TORCH_MODULE(FeatureTransformer);

}  // namespace sfvo::unimatch
