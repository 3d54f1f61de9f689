#include "sfvo/loss/pose_loss.h"

#include "sfvo/geometry/so3.h"

namespace sfvo::loss {

torch::Tensor translation_loss(const torch::Tensor& t_pred, const torch::Tensor& t_gt) {
  TORCH_CHECK(t_pred.dim() == 2 && t_pred.size(1) == 3 && t_pred.sizes() == t_gt.sizes(),
              "translation_loss: expected t_pred and t_gt [B, 3], got ", t_pred.sizes(), " and ", t_gt.sizes());
  return (t_pred - t_gt).abs().sum(1).mean();
}

torch::Tensor rotation_angle(const torch::Tensor& R_pred, const torch::Tensor& R_gt) {
  TORCH_CHECK(R_pred.dim() == 3 && R_pred.size(1) == 3 && R_pred.size(2) == 3 && R_pred.sizes() == R_gt.sizes(),
              "rotation_angle: expected R_pred and R_gt [B, 3, 3], got ", R_pred.sizes(), " and ", R_gt.sizes());
  // The angle of R_pred^T R_gt, atan2 form: stable near 0 and pi, zero gradient at exactly 0.
  return sfvo::rotation_angle(torch::matmul(R_pred.transpose(1, 2), R_gt));
}

torch::Tensor rotation_loss(const torch::Tensor& R_pred, const torch::Tensor& R_gt) {
  return rotation_angle(R_pred, R_gt).mean();
}

}  // namespace sfvo::loss
