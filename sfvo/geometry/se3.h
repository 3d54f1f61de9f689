#pragma once

#include <torch/torch.h>

namespace sfvo {

/// Rigid transforms as homogeneous matrices [..., 4, 4]. Frames: T_a_b maps points from frame b
/// into frame a, so se3_compose(T_a_b, T_b_c) = T_a_c.

/// T = [R t; 0 1]. Shapes: R [..., 3, 3], t [..., 3] -> [..., 4, 4].
torch::Tensor make_pose(const torch::Tensor& R, const torch::Tensor& t);

/// The rotation block [..., 3, 3] and the translation [..., 3] of T [..., 4, 4].
torch::Tensor rotation_of(const torch::Tensor& T);
torch::Tensor translation_of(const torch::Tensor& T);

/// T_a_c = T_a_b * T_b_c. Shapes: [..., 4, 4] (broadcast).
torch::Tensor se3_compose(const torch::Tensor& T_a_b, const torch::Tensor& T_b_c);

/// T_b_a = T_a_b^-1, exact for rigid transforms (R^T, -R^T t). Shapes: [..., 4, 4].
torch::Tensor se3_inverse(const torch::Tensor& T_a_b);

/// exp of a twist xi = (rho, phi): translation part first, rotation vector second (Sophus order);
/// the translation of the result is V(phi) rho. Shapes: [..., 6] -> [..., 4, 4].
torch::Tensor se3_exp(const torch::Tensor& xi);

/// Inverse of se3_exp. Shapes: [..., 4, 4] -> [..., 6].
torch::Tensor se3_log(const torch::Tensor& T);

/// Applies T_a_b to points X_b. Shapes: T [B, 4, 4], X [B, N, 3] -> [B, N, 3].
torch::Tensor transform_points(const torch::Tensor& T_a_b, const torch::Tensor& X_b);

}  // namespace sfvo
