#include "sfvo/model/confidence_head.h"

#include <sstream>
#include <stdexcept>

#include "sfvo/model/unimatch/attention.h"
#include "sfvo/model/unimatch/layer_norm.h"
#include "sfvo/model/unimatch/position.h"

namespace sfvo::model {

void ConfidenceHeadOptions::validate() const {
  std::ostringstream problems;
  auto rule = [&](bool ok, const char* field, auto value, const char* what) {
    if (ok) return;
    if (problems.tellp() > 0) problems << "; ";
    problems << "confidence." << field << " = " << value << " violates " << what;
  };
  rule(d_model > 0, "d_model", d_model, "> 0");
  rule(num_heads > 0 && d_model % num_heads == 0, "num_heads", num_heads, "> 0 and divides d_model");
  rule(encoder_layers >= 0, "encoder_layers", encoder_layers, ">= 0");
  rule(decoder_layers >= 0, "decoder_layers", decoder_layers, ">= 0");
  rule(ffn_dim > 0, "ffn_dim", ffn_dim, "> 0");
  rule(depth_prior_scale >= 0 && std::isfinite(depth_prior_scale), "depth_prior_scale", depth_prior_scale,
       ">= 0 and finite");
  rule(depth_prior_clamp > 0 && std::isfinite(depth_prior_clamp), "depth_prior_clamp", depth_prior_clamp,
       "> 0 and finite");
  if (problems.tellp() > 0) throw std::invalid_argument(problems.str());
}

AttentionLayerImpl::AttentionLayerImpl(int64_t d_model, int64_t num_heads, int64_t ffn_dim, bool cross_attention)
    : num_heads_(num_heads), cross_(cross_attention) {
  TORCH_CHECK(num_heads > 0 && d_model % num_heads == 0, "AttentionLayer: expected num_heads dividing d_model = ",
              d_model, ", got ", num_heads);
  auto linear = [&](const std::string& name) { return register_module(name, torch::nn::Linear(d_model, d_model)); };
  self_attn_q = linear("self_attn_q");
  self_attn_k = linear("self_attn_k");
  self_attn_v = linear("self_attn_v");
  self_attn_out = linear("self_attn_out");
  norm1 = register_module("norm1", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d_model})));
  if (cross_) {
    cross_attn_q = linear("cross_attn_q");
    cross_attn_k = linear("cross_attn_k");
    cross_attn_v = linear("cross_attn_v");
    cross_attn_out = linear("cross_attn_out");
    norm2 = register_module("norm2", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d_model})));
  }
  norm3 = register_module("norm3", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d_model})));
  ffn = register_module("ffn", torch::nn::Sequential(torch::nn::Linear(d_model, ffn_dim), torch::nn::GELU(),
                                                     torch::nn::Linear(ffn_dim, d_model)));
}

torch::Tensor AttentionLayerImpl::attend(const torch::Tensor& queries, const torch::Tensor& keys,
                                         torch::nn::Linear& q, torch::nn::Linear& k, torch::nn::Linear& v,
                                         torch::nn::Linear& out) {
  const int64_t b = queries.size(0), lq = queries.size(1), lk = keys.size(1), c = queries.size(2);
  const int64_t hd = c / num_heads_;
  // Heads onto the batch axis: the single-head kernel (fused on CUDA with LibTorch 2) does the rest.
  auto split = [&](const torch::Tensor& x, int64_t l) {  // [B, L, C] -> [B*H, L, C/H]
    return x.view({b, l, num_heads_, hd}).transpose(1, 2).reshape({b * num_heads_, l, hd});
  };
  const auto attended = unimatch::single_head_attention(split(q->forward(queries), lq), split(k->forward(keys), lk),
                                                        split(v->forward(keys), lk));  // [B*H, Lq, C/H]
  return out->forward(attended.view({b, num_heads_, lq, hd}).transpose(1, 2).reshape({b, lq, c}));
}

torch::Tensor AttentionLayerImpl::forward(const torch::Tensor& tokens, const torch::Tensor& memory) {
  TORCH_CHECK(tokens.dim() == 3, "AttentionLayer: expected tokens [B, L, C], got ", tokens.sizes());
  TORCH_CHECK(cross_ == memory.defined(), "AttentionLayer: ", cross_ ? "expected a memory" : "got an unused memory");
  auto x = tokens;
  auto normed = unimatch::layer_norm(x, norm1);
  x = x + attend(normed, normed, self_attn_q, self_attn_k, self_attn_v, self_attn_out);
  if (cross_) {
    TORCH_CHECK(memory.dim() == 3 && memory.size(0) == x.size(0) && memory.size(2) == x.size(2),
                "AttentionLayer: expected memory [B, M, C] matching tokens ", x.sizes(), ", got ", memory.sizes());
    x = x + attend(unimatch::layer_norm(x, norm2), memory, cross_attn_q, cross_attn_k, cross_attn_v, cross_attn_out);
  }
  return x + ffn->forward(unimatch::layer_norm(x, norm3));
}

namespace {
constexpr int64_t kFieldChannels = 5;  // flow (2), disparity, log depth, valid
}

ConfidenceHeadImpl::ConfidenceHeadImpl(const ConfidenceHeadOptions& options, int64_t stereo_channels,
                                       int64_t flow_channels, int64_t maps_per_direction)
    : options_(options), maps_(maps_per_direction) {
  options_.validate();
  TORCH_CHECK(maps_ == 1 || maps_ == 2, "ConfidenceHead: expected 1 or 2 maps per direction, got ", maps_);
  const int64_t d = options_.d_model;
  fuse = register_module(
      "fuse", torch::nn::Sequential(
                  torch::nn::Conv2d(torch::nn::Conv2dOptions(stereo_channels + flow_channels + kFieldChannels, d, 1)),
                  torch::nn::GELU(), torch::nn::Conv2d(torch::nn::Conv2dOptions(d, d, 1))));
  encoder = register_module("encoder", torch::nn::ModuleList());
  for (int64_t i = 0; i < options_.encoder_layers; ++i)
    encoder->push_back(AttentionLayer(d, options_.num_heads, options_.ffn_dim, false));
  decoder = register_module("decoder", torch::nn::ModuleList());
  for (int64_t i = 0; i < options_.decoder_layers; ++i)
    decoder->push_back(AttentionLayer(d, options_.num_heads, options_.ffn_dim, true));
  forward_out = register_module("forward_out", torch::nn::Linear(d, maps_));
  backward_out = register_module("backward_out", torch::nn::Linear(d, maps_));
  // Small output layers: the maps start close to the depth prior, which the solver converges with,
  // yet every layer below still receives gradient.
  torch::NoGradGuard no_grad;
  for (auto* out : {&forward_out, &backward_out}) {
    (*out)->weight.mul_(0.1);
    (*out)->bias.zero_();
  }
  depth_prior_scale = register_parameter("depth_prior_scale", torch::tensor(options_.depth_prior_scale),
                                         /*requires_grad=*/options_.depth_prior_scale > 0);
}

torch::Tensor ConfidenceHeadImpl::tokens_of(const FrameEvidence& frame) {
  const auto fields = torch::cat({frame.flow, frame.disparity, frame.log_depth, frame.valid}, 1);  // [B, 5, h, w]
  const auto fused = fuse->forward(torch::cat({frame.stereo_features, frame.flow_features, fields}, 1));  // [B, d, h, w]
  const int64_t h = fused.size(2), w = fused.size(3);
  const auto position = position_encoding(h, w, fused.device()).to(fused.scalar_type());  // [d, h, w]
  return (fused + position).flatten(2).transpose(1, 2);                                      // [B, h*w, d]
}

torch::Tensor ConfidenceHeadImpl::position_encoding(int64_t h, int64_t w, const torch::Device& device) {
  return position_cache_.get(h, w, device, [&] { return unimatch::sine_position_encoding(options_.d_model, h, w, device); });
}

torch::Tensor ConfidenceHeadImpl::depth_prior(const FrameEvidence& frame) const {
  // The prior steers the weights; it is not a path for the depth's gradient.
  const auto log_depth = frame.log_depth.detach().flatten(1);  // [B, h*w]
  const auto valid = frame.valid.detach().flatten(1) > 0.5;
  const auto nan = torch::full_like(log_depth, std::numeric_limits<double>::quiet_NaN());
  auto median = std::get<0>(torch::where(valid, log_depth, nan).nanmedian(1, /*keepdim=*/true));  // [B, 1]
  median = torch::where(torch::isfinite(median), median, torch::zeros_like(median));
  const auto offset = (log_depth - median).clamp(-options_.depth_prior_clamp, options_.depth_prior_clamp);
  return torch::where(valid, offset, torch::zeros_like(offset)) * depth_prior_scale;
}

ConfidenceMaps ConfidenceHeadImpl::forward(const FrameEvidence& frame_t, const FrameEvidence& frame_t1) {
  for (const FrameEvidence* f : {&frame_t, &frame_t1}) {
    TORCH_CHECK(f->stereo_features.dim() == 4 && f->flow_features.dim() == 4,
                "ConfidenceHead: expected features [B, C, h, w], got ", f->stereo_features.sizes(), " and ",
                f->flow_features.sizes());
    const auto b = f->stereo_features.size(0), h = f->stereo_features.size(2), w = f->stereo_features.size(3);
    for (const auto& [name, t, c] : {std::tuple{"flow_features", f->flow_features, int64_t{-1}},
                                     std::tuple{"flow", f->flow, int64_t{2}}, std::tuple{"disparity", f->disparity, int64_t{1}},
                                     std::tuple{"log_depth", f->log_depth, int64_t{1}}, std::tuple{"valid", f->valid, int64_t{1}}}) {
      TORCH_CHECK(t.dim() == 4 && t.size(0) == b && t.size(2) == h && t.size(3) == w && (c < 0 || t.size(1) == c),
                  "ConfidenceHead: expected ", name, " [", b, ", ", c < 0 ? std::string("C") : std::to_string(c), ", ",
                  h, ", ", w, "], got ", t.sizes());
    }
  }
  TORCH_CHECK(frame_t.stereo_features.sizes() == frame_t1.stereo_features.sizes(),
              "ConfidenceHead: expected frames t and t+1 of one size, got ", frame_t.stereo_features.sizes(), " and ",
              frame_t1.stereo_features.sizes());
  const int64_t b = frame_t.stereo_features.size(0), h = frame_t.stereo_features.size(2),
                w = frame_t.stereo_features.size(3);

  auto memory = tokens_of(frame_t);  // [B, h*w, d]
  for (const auto& layer : *encoder) memory = layer->as<AttentionLayer>()->forward(memory);
  auto queries = tokens_of(frame_t1);  // [B, h*w, d]
  for (const auto& layer : *decoder) queries = layer->as<AttentionLayer>()->forward(queries, memory);

  auto maps_of = [&](const torch::Tensor& head_logits, const FrameEvidence& frame, torch::Tensor& rotation,
                     torch::Tensor& translation, torch::Tensor& log_rotation,
                     torch::Tensor& log_translation) {  // logits [B, h*w, maps]
    // Under autocast the layers above ran in 16 bits; the maps weigh the solver's sums, so float32.
    const auto logits = head_logits.to(frame.log_depth.scalar_type());
    auto set_map = [&](const torch::Tensor& x, torch::Tensor& map, torch::Tensor& log_map) {
      map = torch::sigmoid(x).view({b, 1, h, w});
      log_map = torch::log_sigmoid(x).view({b, 1, h, w});
    };
    if (maps_ == 1) {
      set_map(logits.select(2, 0), rotation, log_rotation);
      return;
    }
    const auto prior = depth_prior(frame);  // [B, h*w]
    set_map(logits.select(2, 0) + prior, rotation, log_rotation);
    set_map(logits.select(2, 1) - prior, translation, log_translation);
  };
  ConfidenceMaps maps;
  maps_of(forward_out->forward(memory), frame_t, maps.rotation_forward, maps.translation_forward,
          maps.log_rotation_forward, maps.log_translation_forward);
  maps_of(backward_out->forward(queries), frame_t1, maps.rotation_backward, maps.translation_backward,
          maps.log_rotation_backward, maps.log_translation_backward);
  return maps;
}

}  // namespace sfvo::model
