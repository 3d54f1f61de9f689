#include "sfvo/geometry/se3.h"

#include "sfvo/geometry/so3.h"

namespace sfvo {
namespace {

using torch::indexing::Ellipsis;
using torch::indexing::Slice;

void check_pose(const torch::Tensor& T, const char* name) {
  TORCH_CHECK(T.dim() >= 2 && T.size(-1) == 4 && T.size(-2) == 4, name, ": expected shape [..., 4, 4], got ",
              T.sizes());
  TORCH_CHECK(T.is_floating_point(), name, ": expected a floating point tensor, got ", T.scalar_type());
}

// V(phi) = I + B [phi]x + C [phi]x^2 maps rho to the translation; its inverse appears in the log.
// Returns (V, V^-1) with Taylor expansions near phi = 0.
std::pair<torch::Tensor, torch::Tensor> left_jacobian_and_inverse(const torch::Tensor& phi) {
  const auto theta_sq = (phi * phi).sum(-1, true).unsqueeze(-1);  // [..., 1, 1]
  const double threshold = phi.scalar_type() == torch::kFloat64 ? 1e-4 : 1e-2;
  const auto small = theta_sq < threshold * threshold;
  const auto theta_sq_safe = torch::where(small, torch::ones_like(theta_sq), theta_sq);
  const auto theta = theta_sq_safe.sqrt();
  const auto B = torch::where(small, 0.5 - theta_sq / 24.0, (1.0 - theta.cos()) / theta_sq_safe);
  const auto C = torch::where(small, 1.0 / 6.0 - theta_sq / 120.0, (theta - theta.sin()) / (theta_sq_safe * theta));
  // V^-1 = I - 1/2 [phi]x + D [phi]x^2 with D = (1 - theta sin(theta) / (2 (1 - cos(theta)))) / theta^2.
  const auto D = torch::where(small, 1.0 / 12.0 + theta_sq / 720.0,
                              (1.0 - theta * theta.sin() / (2.0 * (1.0 - theta.cos()))) / theta_sq_safe);
  const auto K = hat(phi);
  const auto K2 = torch::matmul(K, K);
  const auto eye = torch::eye(3, phi.options()).expand_as(K);
  return {eye + B * K + C * K2, eye - 0.5 * K + D * K2};
}

}  // namespace

torch::Tensor make_pose(const torch::Tensor& R, const torch::Tensor& t) {
  TORCH_CHECK(R.dim() >= 2 && R.size(-1) == 3 && R.size(-2) == 3, "make_pose: expected R [..., 3, 3], got ", R.sizes());
  TORCH_CHECK(t.dim() == R.dim() - 1 && t.size(-1) == 3, "make_pose: expected t [..., 3] matching R ", R.sizes(),
              ", got ", t.sizes());
  auto bottom_shape = R.sizes().vec();
  bottom_shape[R.dim() - 2] = 1;
  bottom_shape[R.dim() - 1] = 4;
  auto bottom = torch::zeros(bottom_shape, R.options());  // [..., 1, 4] = (0, 0, 0, 1)
  bottom.select(-1, 3).fill_(1.0);
  const auto top = torch::cat({R, t.unsqueeze(-1)}, -1);  // [..., 3, 4]
  return torch::cat({top, bottom}, -2);
}

torch::Tensor rotation_of(const torch::Tensor& T) {
  check_pose(T, "rotation_of(T)");
  return T.index({Ellipsis, Slice(0, 3), Slice(0, 3)});
}

torch::Tensor translation_of(const torch::Tensor& T) {
  check_pose(T, "translation_of(T)");
  return T.index({Ellipsis, Slice(0, 3), 3});
}

torch::Tensor se3_compose(const torch::Tensor& T_a_b, const torch::Tensor& T_b_c) {
  check_pose(T_a_b, "se3_compose(T_a_b)");
  check_pose(T_b_c, "se3_compose(T_b_c)");
  return torch::matmul(T_a_b, T_b_c);
}

torch::Tensor se3_inverse(const torch::Tensor& T_a_b) {
  check_pose(T_a_b, "se3_inverse(T_a_b)");
  const auto R_b_a = rotation_of(T_a_b).transpose(-1, -2);
  const auto t_b_a = -torch::matmul(R_b_a, translation_of(T_a_b).unsqueeze(-1)).squeeze(-1);
  return make_pose(R_b_a, t_b_a);
}

torch::Tensor se3_exp(const torch::Tensor& xi) {
  TORCH_CHECK(xi.dim() >= 1 && xi.size(-1) == 6, "se3_exp(xi): expected shape [..., 6], got ", xi.sizes());
  const auto rho = xi.narrow(-1, 0, 3);
  const auto phi = xi.narrow(-1, 3, 3);
  const auto V = left_jacobian_and_inverse(phi).first;
  return make_pose(so3_exp(phi), torch::matmul(V, rho.unsqueeze(-1)).squeeze(-1));
}

torch::Tensor se3_log(const torch::Tensor& T) {
  check_pose(T, "se3_log(T)");
  const auto phi = so3_log(rotation_of(T));
  const auto V_inverse = left_jacobian_and_inverse(phi).second;
  const auto rho = torch::matmul(V_inverse, translation_of(T).unsqueeze(-1)).squeeze(-1);
  return torch::cat({rho, phi}, -1);
}

torch::Tensor transform_points(const torch::Tensor& T_a_b, const torch::Tensor& X_b) {
  check_pose(T_a_b, "transform_points(T_a_b)");
  TORCH_CHECK(X_b.dim() == 3 && X_b.size(-1) == 3 && T_a_b.dim() == 3 && T_a_b.size(0) == X_b.size(0),
              "transform_points: expected T [B, 4, 4] and X [B, N, 3], got ", T_a_b.sizes(), " and ", X_b.sizes());
  return torch::matmul(X_b, rotation_of(T_a_b).transpose(1, 2)) + translation_of(T_a_b).unsqueeze(1);
}

}  // namespace sfvo
