#include "sfvo/loss/pose_loss.h"

namespace sfvo::loss {

torch::Tensor translation_loss(const torch::Tensor& t_pred, const torch::Tensor& t_gt) {
  TORCH_CHECK(t_pred.dim() == 2 && t_pred.size(1) == 3 && t_pred.sizes() == t_gt.sizes(),
              "translation_loss: expected t_pred and t_gt [B, 3], got ", t_pred.sizes(), " and ", t_gt.sizes());
  return (t_pred - t_gt).abs().sum(1).mean();
}

torch::Tensor rotation_angle(const torch::Tensor& R_pred, const torch::Tensor& R_gt) {
  TORCH_CHECK(R_pred.dim() == 3 && R_pred.size(1) == 3 && R_pred.size(2) == 3 && R_pred.sizes() == R_gt.sizes(),
              "rotation_angle: expected R_pred and R_gt [B, 3, 3], got ", R_pred.sizes(), " and ", R_gt.sizes());
  const torch::Tensor M = torch::matmul(R_pred.transpose(1, 2), R_gt);  // [B, 3, 3]
  const torch::Tensor skew = torch::stack({M.select(1, 2).select(1, 1) - M.select(1, 1).select(1, 2),
                                           M.select(1, 0).select(1, 2) - M.select(1, 2).select(1, 0),
                                           M.select(1, 1).select(1, 0) - M.select(1, 0).select(1, 1)},
                                          1) * 0.5;  // [B, 3], |skew| = sin theta
  // sqrt has an infinite derivative at 0 (theta = 0 or pi): the clamp makes that gradient zero
  // instead, a valid subgradient of the cone-shaped |theta| there.
  const double tiny = R_pred.scalar_type() == torch::kFloat64 ? 1e-300 : 1e-30;
  const torch::Tensor sin_theta = skew.pow(2).sum(1).clamp_min(tiny).sqrt();  // [B]
  const torch::Tensor cos_theta = (M.diagonal(0, 1, 2).sum(1) - 1) * 0.5;      // [B]
  return torch::atan2(sin_theta, cos_theta);
}

torch::Tensor rotation_loss(const torch::Tensor& R_pred, const torch::Tensor& R_gt) {
  return rotation_angle(R_pred, R_gt).mean();
}

}  // namespace sfvo::loss
