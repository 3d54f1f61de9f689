#include "sfvo/model/unimatch/matching.h"

#include <cmath>
#include <limits>

#include "sfvo/model/unimatch/attention.h"
#include "sfvo/model/unimatch/precision.h"

namespace sfvo::unimatch {
namespace {

// Pixel coordinates (x, y) of an H x W grid. Shapes: [H*W, 2].
torch::Tensor pixel_grid(int64_t h, int64_t w, const torch::TensorOptions& options) {
  const auto ys = torch::arange(h, options).view({h, 1}).expand({h, w});
  const auto xs = torch::arange(w, options).view({1, w}).expand({h, w});
  return torch::stack({xs, ys}, -1).view({h * w, 2});
}

}  // namespace

torch::Tensor global_correlation_softmax_flow(const torch::Tensor& feature0, const torch::Tensor& feature1,
                                              bool bidirectional) {
  TORCH_CHECK(feature0.dim() == 4 && feature0.sizes() == feature1.sizes(),
              "global_correlation_softmax_flow: expected two [B, C, H, W] of one shape, got ", feature0.sizes(),
              " and ", feature1.sizes());
  const int64_t b = feature0.size(0), c = feature0.size(1), h = feature0.size(2), w = feature0.size(3);
  if (fused_attention_available(feature0)) {
    // Matching is attention with the pixel coordinates as values; the fused kernel never forms
    // the [HW, HW] correlation. Coordinates never round to bf16 (see FullPrecisionScope); under TF32
    // they run in float16, where they are exact (fused_attention_values).
    FullPrecisionScope full_precision;
    // Contiguous channels: the fused kernels need a unit stride on the last dimension.
    const auto f0 = feature0.flatten(2).transpose(1, 2).to(torch::kFloat32).contiguous();  // [B, HW, C]
    const auto f1 = feature1.flatten(2).transpose(1, 2).to(torch::kFloat32).contiguous();  // [B, HW, C]
    const auto grid = pixel_grid(h, w, f0.options());                           // [HW, 2]
    const auto values = grid.unsqueeze(0).expand({b, h * w, 2});
    auto to_flow = [&](const torch::Tensor& match) { return (match - grid).transpose(1, 2).reshape({b, 2, h, w}); };
    const auto forward = to_flow(fused_attention_values(f0, f1, values));
    if (!bidirectional) return forward;
    return torch::cat({forward, to_flow(fused_attention_values(f1, f0, values))}, 0);  // [2B, 2, H, W]
  }
  const auto f0 = feature0.flatten(2).transpose(1, 2);                                            // [B, HW, C]
  const auto f1 = feature1.flatten(2);                                                            // [B, C, HW]
  const auto correlation = torch::bmm(f0, f1) / std::sqrt(static_cast<double>(c));               // [B, HW, HW]
  auto to_flow = [&](const torch::Tensor& prob) {  // [B, HW, HW] rows sum to 1 -> [B, 2, H, W]
    FullPrecisionScope full_precision;
    const auto grid = pixel_grid(h, w, prob.options());  // [HW, 2]
    return (torch::matmul(prob, grid) - grid).transpose(1, 2).reshape({b, 2, h, w});
  };
  const auto forward = to_flow(torch::softmax(correlation, -1));
  if (!bidirectional) return forward;
  // Backward flow is the softmax of the transposed correlation; softmax over dim 1 and a
  // transpose gives it without materialising the transposed copy.
  const auto backward = to_flow(torch::softmax(correlation, 1).transpose(1, 2));
  return torch::cat({forward, backward}, 0);  // [2B, 2, H, W]
}

torch::Tensor global_correlation_softmax_stereo(const torch::Tensor& left, const torch::Tensor& right) {
  TORCH_CHECK(left.dim() == 4 && left.sizes() == right.sizes(),
              "global_correlation_softmax_stereo: expected two [B, C, H, W] of one shape, got ", left.sizes(), " and ",
              right.sizes());
  const int64_t c = left.size(1), w = left.size(3);
  if (fused_attention_available(left)) {
    // Row-wise attention with x coordinates as values; "causal" keeps matches x' <= x.
    FullPrecisionScope full_precision;
    const int64_t b = left.size(0), h = left.size(2);
    const auto f0 = left.permute({0, 2, 3, 1}).reshape({b * h, w, c}).to(torch::kFloat32);   // [B*H, W, C]
    const auto f1 = right.permute({0, 2, 3, 1}).reshape({b * h, w, c}).to(torch::kFloat32);  // [B*H, W, C]
    const auto xs = torch::arange(w, f0.options());                                           // [W]
    const auto match = fused_attention_values(f0, f1, xs.view({1, w, 1}).expand({b * h, w, 1}), true);
    return (xs - match.view({b, h, w})).unsqueeze(1);  // [B, 1, H, W]
  }
  const auto f0 = left.permute({0, 2, 3, 1});   // [B, H, W, C]
  const auto f1 = right.permute({0, 2, 1, 3});  // [B, H, C, W]
  auto correlation = torch::matmul(f0, f1) / std::sqrt(static_cast<double>(c));  // [B, H, W, W]
  // A left pixel x matches right pixels x' <= x only.
  const auto invalid = torch::ones({w, w}, left.options().dtype(torch::kBool)).triu(1);  // [W, W]
  // -inf rather than upstream's -1e9 (same softmax in float32) so that fp16 autocast cannot overflow;
  // every row keeps its diagonal, so no row is all -inf.
  correlation = correlation.masked_fill(invalid, -std::numeric_limits<float>::infinity());
  const auto prob = torch::softmax(correlation, -1);  // [B, H, W, W]
  FullPrecisionScope full_precision;
  const auto xs = torch::arange(w, prob.options());   // [W]
  const auto correspondence = torch::matmul(prob, xs);  // [B, H, W]
  return (xs - correspondence).unsqueeze(1);             // [B, 1, H, W]
}

}  // namespace sfvo::unimatch
