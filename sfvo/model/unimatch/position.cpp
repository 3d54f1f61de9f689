#include "sfvo/model/unimatch/position.h"

#include <cmath>

namespace sfvo::unimatch {

torch::Tensor sine_position_encoding(int64_t channels, int64_t h, int64_t w, const torch::Device& device) {
  TORCH_CHECK(channels > 0 && channels % 4 == 0, "sine_position_encoding: expected channels divisible by 4, got ",
              channels);
  const int64_t num_pos_feats = channels / 2;
  const double scale = 2.0 * M_PI;
  const double eps = 1e-6;
  const auto f32 = torch::TensorOptions().dtype(torch::kFloat32).device(device);
  // cumsum of ones, normalised by the last value: (i + 1) / (n + eps) * 2 pi, in float32 as upstream.
  const auto y_embed = torch::arange(1, h + 1, f32) / (static_cast<float>(h) + eps) * scale;  // [h]
  const auto x_embed = torch::arange(1, w + 1, f32) / (static_cast<float>(w) + eps) * scale;  // [w]
  auto dim_t = torch::arange(num_pos_feats, f32);
  dim_t = torch::pow(10000.0, 2 * torch::floor(dim_t / 2) / num_pos_feats);  // [F]
  // Even features take sin, odd ones cos, interleaved (upstream stacks sin(0::2), cos(1::2)).
  auto encode = [&](const torch::Tensor& embed) {  // [n] -> [n, F]
    const auto angles = embed.unsqueeze(1) / dim_t;  // [n, F]
    using torch::indexing::Slice;
    const auto sin = angles.index({Slice(), Slice(0, torch::indexing::None, 2)}).sin();
    const auto cos = angles.index({Slice(), Slice(1, torch::indexing::None, 2)}).cos();
    return torch::stack({sin, cos}, 2).flatten(1);  // [n, F]
  };
  const auto pos_y = encode(y_embed).t().unsqueeze(2).expand({num_pos_feats, h, w});  // [F, h, w]
  const auto pos_x = encode(x_embed).t().unsqueeze(1).expand({num_pos_feats, h, w});  // [F, h, w]
  return torch::cat({pos_y, pos_x}, 0).contiguous();                                   // [C, h, w]
}

torch::Tensor windowed_position_encoding(int64_t channels, int64_t height, int64_t width, int64_t attn_splits,
                                         const torch::Device& device) {
  TORCH_CHECK(attn_splits >= 1 && height % attn_splits == 0 && width % attn_splits == 0,
              "windowed_position_encoding: expected a size divisible by attn_splits = ", attn_splits, ", got ",
              height, "x", width);
  const auto window = sine_position_encoding(channels, height / attn_splits, width / attn_splits, device);
  return window.repeat({1, attn_splits, attn_splits});  // [C, H, W]
}

}  // namespace sfvo::unimatch
