#include "sfvo/loss/masked_mean.h"

namespace sfvo::loss {

torch::Tensor masked_mean(const torch::Tensor& values, const torch::Tensor& mask) {
  const torch::Tensor keep = (mask > 0).expand_as(values);
  // where, not multiply: a NaN or inf in a masked-out entry must not survive as NaN * 0.
  const torch::Tensor kept = torch::where(keep, values, torch::zeros_like(values));
  const torch::Tensor count = keep.sum().to(values.scalar_type());
  return kept.sum() / count.clamp_min(1.0);
}

}  // namespace sfvo::loss
