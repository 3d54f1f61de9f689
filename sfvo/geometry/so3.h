#pragma once

#include <torch/torch.h>

namespace sfvo {

/// Skew-symmetric matrix [v]x with [v]x w = v × w. Shapes: [..., 3] -> [..., 3, 3].
torch::Tensor hat(const torch::Tensor& v);

/// Inverse of hat for skew-symmetric input (reads the lower triangle). Shapes: [..., 3, 3] -> [..., 3].
torch::Tensor vee(const torch::Tensor& Omega);

/// Rodrigues' formula R = exp([omega]x), with Taylor expansions near omega = 0 so that values and
/// gradients stay exact and finite there. Shapes: [..., 3] -> [..., 3, 3].
torch::Tensor so3_exp(const torch::Tensor& omega);

/// The rotation vector omega with exp([omega]x) = R and |omega| in [0, pi]. Stable near 0 (Taylor) and
/// near pi (axis from the symmetric part). Shapes: [..., 3, 3] -> [..., 3].
torch::Tensor so3_log(const torch::Tensor& R);

/// Rotation angle in [0, pi] in radians, atan2(|skew part|, (tr R - 1)/2): accurate at both ends,
/// unlike acos of the trace. The gradient at exactly 0 is 0. Shapes: [..., 3, 3] -> [...].
torch::Tensor rotation_angle(const torch::Tensor& R);

/// Projects nearly-orthogonal matrices onto SO(3) (SVD, det fixed to +1). Shapes: [..., 3, 3].
torch::Tensor orthonormalize(const torch::Tensor& R);

}  // namespace sfvo
