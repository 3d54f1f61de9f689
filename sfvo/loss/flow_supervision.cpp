#include "sfvo/loss/flow_supervision.h"

#include "sfvo/loss/masked_mean.h"

namespace F = torch::nn::functional;

namespace sfvo::loss {

ReducedField reduce_field(const torch::Tensor& field, const torch::Tensor& valid, int64_t factor,
                          double min_valid_share) {
  TORCH_CHECK(field.dim() == 4 && valid.dim() == 4 && valid.size(1) == 1 && field.size(0) == valid.size(0) &&
                  field.size(2) == valid.size(2) && field.size(3) == valid.size(3),
              "reduce_field: expected field [B, C, H, W] and valid [B, 1, H, W], got ", field.sizes(), " and ",
              valid.sizes());
  TORCH_CHECK(factor >= 1 && field.size(2) % factor == 0 && field.size(3) % factor == 0,
              "reduce_field: expected H and W multiples of ", factor, ", got ", field.sizes());
  const auto finite = torch::isfinite(field).all(1, /*keepdim=*/true);                      // [B, 1, H, W]
  const auto mask = ((valid > 0) & finite).to(field.scalar_type());                          // [B, 1, H, W]
  const auto values = torch::where(mask > 0, field, torch::zeros_like(field));               // [B, C, H, W]
  const auto pool = F::AvgPool2dFuncOptions(factor).stride(factor);
  const auto share = F::avg_pool2d(mask, pool);                                              // [B, 1, h, w]
  const auto sum = F::avg_pool2d(values * mask, pool);                                       // [B, C, h, w]
  ReducedField out;
  out.valid = share >= min_valid_share;
  out.values = torch::where(out.valid, sum / share.clamp_min(1e-12), torch::zeros_like(sum)) / static_cast<double>(factor);
  return out;
}

torch::Tensor end_point_error(const torch::Tensor& prediction, const torch::Tensor& target, const torch::Tensor& valid) {
  TORCH_CHECK(prediction.sizes() == target.sizes(), "end_point_error: expected prediction and target of one shape, got ",
              prediction.sizes(), " and ", target.sizes());
  const auto keep = (valid > 0) & torch::isfinite(target).all(1, true);
  const auto safe_target = torch::where(keep, target, prediction.detach());
  // sqrt'(0) is infinite: a small epsilon keeps the gradient of exact matches finite.
  const auto error = ((prediction - safe_target).pow(2).sum(1, true) + 1e-12).sqrt();  // [B, 1, h, w]
  return masked_mean(error, keep.to(prediction.scalar_type()));
}

GainSums gain_sums(const torch::Tensor& prediction, const torch::Tensor& target, const torch::Tensor& weight) {
  return {(weight * (prediction * target).sum(1, true)).flatten(1).sum(1),
          (weight * target.pow(2).sum(1, true)).flatten(1).sum(1)};
}

torch::Tensor gain_shortfall(const torch::Tensor& prediction, const torch::Tensor& target, const torch::Tensor& valid) {
  TORCH_CHECK(prediction.sizes() == target.sizes(), "gain_shortfall: expected prediction and target of one shape, got ",
              prediction.sizes(), " and ", target.sizes());
  const auto keep = ((valid > 0) & torch::isfinite(target).all(1, true)).to(prediction.scalar_type());
  const auto safe_target = torch::where(keep > 0, target, torch::zeros_like(target));
  const auto sums = gain_sums(prediction, safe_target, keep);
  const auto moving = sums.length > kMinGainLength;
  // A sample that does not move divides by 1 and is masked out: no 0/0 in the graph.
  const auto gain = sums.along / torch::where(moving, sums.length, torch::ones_like(sums.length));
  const auto weight = moving.to(prediction.scalar_type());
  return ((1.0 - gain).abs() * weight).sum() / weight.sum().clamp_min(1.0);
}

}  // namespace sfvo::loss
