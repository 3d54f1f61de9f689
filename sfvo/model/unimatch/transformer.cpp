#include "sfvo/model/unimatch/transformer.h"

#include "sfvo/model/unimatch/layer_norm.h"

namespace sfvo::unimatch {

TransformerLayerImpl::TransformerLayerImpl(int64_t d_model, bool no_ffn, int64_t ffn_dim_expansion) {
  auto linear = [](int64_t in, int64_t out) { return torch::nn::Linear(torch::nn::LinearOptions(in, out).bias(false)); };
  q_proj = register_module("q_proj", linear(d_model, d_model));
  k_proj = register_module("k_proj", linear(d_model, d_model));
  v_proj = register_module("v_proj", linear(d_model, d_model));
  merge = register_module("merge", linear(d_model, d_model));
  norm1 = register_module("norm1", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d_model})));
  if (!no_ffn) {
    const int64_t in_channels = 2 * d_model;
    mlp = register_module("mlp", torch::nn::Sequential(linear(in_channels, in_channels * ffn_dim_expansion),
                                                       torch::nn::GELU(),
                                                       linear(in_channels * ffn_dim_expansion, d_model)));
    norm2 = register_module("norm2", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d_model})));
  }
}

torch::Tensor TransformerLayerImpl::attend(const torch::Tensor& source, const torch::Tensor& target,
                                           const AttentionSpec& spec) {
  const bool self = !target.defined();
  const int64_t b = source.size(0), c = source.size(2);
  const int64_t h = spec.layout.height, w = spec.layout.width;
  switch (spec.kind) {
    case AttentionKind::kSplitWindow2d: {
      // Projections are per token, so the window permutation is applied to the inputs once
      // instead of to q, k and v separately.
      const auto src = spec.layout.partition(source);              // [B*K*K, Lw, C]
      const auto tgt = self ? src : spec.layout.partition(target);  // [B*K*K, Lw, C]
      const auto out = single_head_attention(q_proj->forward(src), k_proj->forward(tgt), v_proj->forward(tgt),
                                                    spec.layout.shifted ? spec.shift_mask : torch::Tensor());
      return spec.layout.merge(out);  // [B, H*W, C]
    }
    case AttentionKind::kFull1d: {
      const auto& tgt = self ? source : target;
      const auto q = q_proj->forward(source).view({b * h, w, c});  // [B*H, W, C]
      const auto k = k_proj->forward(tgt).view({b * h, w, c});
      const auto v = v_proj->forward(tgt).view({b * h, w, c});
      return single_head_attention(q, k, v).view({b, h * w, c});
    }
    case AttentionKind::kFull2d:
    default: {
      const auto& tgt = self ? source : target;
      return single_head_attention(q_proj->forward(source), k_proj->forward(tgt), v_proj->forward(tgt));
    }
  }
}

torch::Tensor TransformerLayerImpl::forward(const torch::Tensor& source, const torch::Tensor& target,
                                            const AttentionSpec& spec) {
  TORCH_CHECK(source.dim() == 3 && source.size(1) == spec.layout.height * spec.layout.width,
              "TransformerLayer: expected source [B, ", spec.layout.height, "*", spec.layout.width, ", C], got ",
              source.sizes());
  TORCH_CHECK(!target.defined() || target.sizes() == source.sizes(), "TransformerLayer: expected target ",
              source.sizes(), ", got ", target.sizes());
  auto message = layer_norm(merge->forward(attend(source, target, spec)), norm1);  // [B, L, C]
  if (mlp) message = layer_norm(mlp->forward(torch::cat({source, message}, -1)), norm2);
  return source + message;
}

TransformerBlockImpl::TransformerBlockImpl(int64_t d_model, int64_t ffn_dim_expansion) {
  self_attn = register_module("self_attn", TransformerLayer(d_model, true, ffn_dim_expansion));
  cross_attn_ffn = register_module("cross_attn_ffn", TransformerLayer(d_model, false, ffn_dim_expansion));
}

torch::Tensor TransformerBlockImpl::forward(const torch::Tensor& source, const torch::Tensor& target,
                                            const AttentionSpec& self_spec, const AttentionSpec& cross_spec) {
  const auto updated = self_attn->forward(source, torch::Tensor(), self_spec);
  return cross_attn_ffn->forward(updated, target, cross_spec);
}

FeatureTransformerImpl::FeatureTransformerImpl(const UniMatchOptions& options) : options_(options) {
  layers = register_module("layers", torch::nn::ModuleList());
  for (int64_t i = 0; i < options.num_transformer_layers; ++i) {
    blocks_.emplace_back(options.feature_channels, options.ffn_dim_expansion);
    layers->push_back(blocks_.back());
  }
}

FeatureTransformerImpl::Output FeatureTransformerImpl::forward(const torch::Tensor& feature0,
                                                               const torch::Tensor& feature1,
                                                               std::optional<Task> task) {
  TORCH_CHECK(feature0.dim() == 4 && feature0.sizes() == feature1.sizes() &&
                  feature0.size(1) == options_.feature_channels,
              "FeatureTransformer: expected two [B, ", options_.feature_channels, ", H, W], got ", feature0.sizes(),
              " and ", feature1.sizes());
  const int64_t b = feature0.size(0), c = feature0.size(1), h = feature0.size(2), w = feature0.size(3);
  const int64_t splits = options_.attn_splits;
  TORCH_CHECK(h % splits == 0 && w % splits == 0, "FeatureTransformer: expected a 1/8 size divisible by attn_splits = ",
              splits, ", got ", h, "x", w);

  const bool windowed = splits > 1;
  AttentionSpec plain;
  plain.kind = windowed ? AttentionKind::kSplitWindow2d : AttentionKind::kFull2d;
  plain.layout = WindowLayout{h, w, splits, false};
  AttentionSpec shifted = plain;
  if (windowed) {
    shifted.layout.shifted = true;
    // Traced, the mask is computed from the H*W region labels (shifted_window_mask), not stored.
    shifted.shift_mask = mask_cache_
                             .get(h, w, feature0.device(),
                                  [&] { return shifted_window_mask(shifted.layout, feature0.device()); })
                             .to(feature0.scalar_type());
  }
  AttentionSpec row;  // stereo cross attention: full attention along each row
  row.kind = AttentionKind::kFull1d;
  row.layout = WindowLayout{h, w, 1, false};

  // Both directions in one batch: [f0; f1] attends to [f1; f0].
  auto tokens = [](const torch::Tensor& f) { return f.flatten(2).transpose(1, 2); };  // [B, H*W, C]
  auto concat0 = torch::cat({tokens(feature0), tokens(feature1)}, 0);               // [2B, H*W, C]
  auto swap = [b](const torch::Tensor& x) { return torch::cat({x.narrow(0, b, b), x.narrow(0, 0, b)}, 0); };
  auto concat1 = swap(concat0);
  for (size_t i = 0; i < blocks_.size(); ++i) {
    const AttentionSpec& self_spec = (windowed && i % 2 == 1) ? shifted : plain;
    const AttentionSpec& cross_spec = task.value_or(options_.task) == Task::kStereo ? row : self_spec;
    concat0 = blocks_[i]->forward(concat0, concat1, self_spec, cross_spec);
    if (i + 1 < blocks_.size()) concat1 = swap(concat0);
  }
  auto to_map = [&](const torch::Tensor& x) { return x.view({b, h, w, c}).permute({0, 3, 1, 2}).contiguous(); };
  return {to_map(concat0.narrow(0, 0, b)), to_map(concat0.narrow(0, b, b))};
}

}  // namespace sfvo::unimatch
