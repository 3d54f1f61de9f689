#pragma once

#include <torch/torch.h>

namespace sfvo::loss {

/// L_trans = ||t_pred - t_gt||_1, averaged over the batch.
/// Shapes: t_pred, t_gt [B, 3]; returns a 0-dim tensor. Units: metres.
torch::Tensor translation_loss(const torch::Tensor& t_pred, const torch::Tensor& t_gt);

/// The angle of R_pred^T R_gt per sample, theta = atan2(|skew|, (tr - 1) / 2) with skew the axial
/// vector of (M - M^T) / 2 (|skew| = sin theta). Equal to acos((tr - 1) / 2) for rotations, but its
/// gradient stays accurate for theta -> 0 and finite (zero) at theta = 0 and theta = pi exactly,
/// where acos' derivative is infinite.
/// Shapes: R_pred, R_gt [B, 3, 3]; returns [B] in radians, in [0, pi].
torch::Tensor rotation_angle(const torch::Tensor& R_pred, const torch::Tensor& R_gt);

/// L_rot = mean over the batch of rotation_angle(R_pred, R_gt), in radians.
/// Shapes: R_pred, R_gt [B, 3, 3]; returns a 0-dim tensor.
torch::Tensor rotation_loss(const torch::Tensor& R_pred, const torch::Tensor& R_gt);

}  // namespace sfvo::loss
