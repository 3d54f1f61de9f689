#include "sfvo/model/unimatch/unimatch.h"

#include "sfvo/model/unimatch/matching.h"
#include "sfvo/model/unimatch/position.h"
#include "sfvo/model/unimatch/upsampler.h"

namespace sfvo::unimatch {

torch::Tensor normalize_imagenet(const torch::Tensor& image) {
  TORCH_CHECK(image.dim() == 4 && image.size(1) == 3, "normalize_imagenet: expected [B, 3, H, W], got ",
              image.sizes());
  const auto options = torch::TensorOptions().dtype(torch::kFloat32).device(image.device());
  // Filled on the device: a host tensor copied over would stop CUDA graph capture.
  auto mean = torch::empty({1, 3, 1, 1}, options), std = torch::empty({1, 3, 1, 1}, options);
  const float means[3] = {0.485f, 0.456f, 0.406f}, stds[3] = {0.229f, 0.224f, 0.225f};
  for (int64_t c = 0; c < 3; ++c) {
    mean.select(1, c).fill_(means[c]);
    std.select(1, c).fill_(stds[c]);
  }
  return (image.to(torch::kFloat32) / 255.0 - mean) / std;
}

UniMatchImpl::UniMatchImpl(const UniMatchOptions& options) : options_(options) {
  options_.validate();
  backbone = register_module("backbone", CNNEncoder(options_.feature_channels));
  transformer = register_module("transformer", FeatureTransformer(options_));
  feature_flow_attn = register_module("feature_flow_attn", SelfAttnPropagation(options_.feature_channels));
  if (options_.with_upsampler) {
    upsampler = register_module("upsampler", make_upsampler(options_.feature_channels, options_.upsample_factor));
  }
}

torch::Tensor UniMatchImpl::position_encoding(int64_t h, int64_t w, const torch::Device& device) {
  return position_cache_.get(h, w, device, [&] {
    return windowed_position_encoding(options_.feature_channels, h, w, options_.attn_splits, device);
  });
}

torch::Tensor UniMatchImpl::backbone_features(const torch::Tensor& image, std::optional<Task> task) {
  TORCH_CHECK(image.dim() == 4 && image.size(1) == 3 && image.is_floating_point(),
              "UniMatch::backbone_features: expected a floating-point image [B, 3, H, W], got ", image.sizes());
  return backbone->forward(task.value_or(options_.task) == Task::kFlow ? normalize_imagenet(image) : image);
}

MatchOutput UniMatchImpl::forward(const torch::Tensor& image0, const torch::Tensor& image1,
                                  const MatchRequest& request) {
  const Task task = request.task.value_or(options_.task);
  const bool flow = task == Task::kFlow;
  const int64_t divisor = options_.size_divisor();
  TORCH_CHECK(image0.dim() == 4 && image0.size(1) == 3 && image0.sizes() == image1.sizes(),
              "UniMatch: expected image0 and image1 [B, 3, H, W] of one shape, got ", image0.sizes(), " and ",
              image1.sizes());
  TORCH_CHECK(image0.size(2) % divisor == 0 && image0.size(3) % divisor == 0, "UniMatch: expected H and W divisible by ",
              divisor, " (pad with InputPadder), got ", image0.size(2), "x", image0.size(3));
  TORCH_CHECK(image0.is_floating_point() && image0.scalar_type() == image1.scalar_type() &&
                  image0.device() == image1.device(),
              "UniMatch: expected floating-point images of one dtype and device, got ", image0.scalar_type(), " on ",
              image0.device(), " and ", image1.scalar_type(), " on ", image1.device());
  TORCH_CHECK(flow || !request.bidirectional, "UniMatch: bidirectional output exists for the flow task only");
  TORCH_CHECK(!request.full_resolution || options_.with_upsampler,
              "UniMatch: full-resolution output requested from a model built without the upsampler");

  MatchOutput out;
  const int64_t b = image0.size(0);
  if (request.image0_features.defined() || request.image1_features.defined()) {
    // Features an earlier pass computed stand in for the backbone's run on their image.
    auto features = [&](const torch::Tensor& given, const torch::Tensor& image, const char* name) {
      if (!given.defined()) return backbone_features(image, task);  // [B, C, h, w]
      TORCH_CHECK(given.dim() == 4 && given.size(0) == b && given.size(1) == options_.feature_channels &&
                      given.size(2) == image.size(2) / 8 && given.size(3) == image.size(3) / 8 &&
                      given.device() == image.device(),
                  "UniMatch: expected ", name, " [", b, ", ", options_.feature_channels, ", ", image.size(2) / 8, ", ",
                  image.size(3) / 8, "] on ", image.device(), ", got ", given.sizes(), " on ", given.device());
      return given;
    };
    auto f0 = features(request.image0_features, image0, "image0_features");
    auto f1 = features(request.image1_features, image1, "image1_features");
    // Kept features may come from another precision (a first frame outside autocast): both in the
    // dtype of the ones computed now, or of image0's where both are given.
    const auto dtype = request.image1_features.defined() ? f0.scalar_type() : f1.scalar_type();
    out.backbone_features = torch::cat({f0.to(dtype), f1.to(dtype)}, 0);  // [2B, C, h, w]
  } else {
    const auto images = flow ? normalize_imagenet(torch::cat({image0, image1}, 0)) : torch::cat({image0, image1}, 0);
    out.backbone_features = backbone->forward(images);  // [2B, C, h, w]
  }
  const int64_t h = out.backbone_features.size(2), w = out.backbone_features.size(3);

  const auto pos = position_encoding(h, w, image0.device());  // [C, h, w]
  const auto transformed = transformer->forward(out.backbone_features.narrow(0, 0, b) + pos,
                                                out.backbone_features.narrow(0, b, b) + pos, task);
  out.feature0 = transformed.feature0;
  out.feature1 = transformed.feature1;

  torch::Tensor query_features;  // the features whose self-attention propagates the estimate
  if (flow) {
    out.matching = global_correlation_softmax_flow(out.feature0, out.feature1, request.bidirectional);
    query_features = request.bidirectional ? torch::cat({out.feature0, out.feature1}, 0) : out.feature0;
  } else {
    out.matching = global_correlation_softmax_stereo(out.feature0, out.feature1).clamp_min(0);
    query_features = out.feature0;
  }
  // Upstream propagates a detached copy of the matching output (the propagation's gradient reaches
  // the features through its attention weights only); the released weights were trained so.
  out.propagated = feature_flow_attn->forward(query_features, out.matching.detach());

  if (request.full_resolution) {
    const int64_t factor = options_.upsample_factor;
    if (flow) {
      out.full_res = convex_upsample(out.propagated, upsampler->forward(torch::cat({out.propagated, query_features}, 1)),
                                     factor);
    } else {
      // The upsampler was trained on the flow-like vector (-disparity, 0).
      const auto as_flow = torch::cat({-out.propagated, torch::zeros_like(out.propagated)}, 1);  // [B, 2, h, w]
      const auto mask = upsampler->forward(torch::cat({as_flow, query_features}, 1));
      out.full_res = convex_upsample(out.propagated, mask, factor);  // linear in the flow: the sign cancels
    }
  }
  return out;
}

}  // namespace sfvo::unimatch
