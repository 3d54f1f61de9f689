#include "sfvo/geometry/so3.h"

#include <cmath>

namespace sfvo {
namespace {

void check_vector3(const torch::Tensor& v, const char* name) {
  TORCH_CHECK(v.dim() >= 1 && v.size(-1) == 3, name, ": expected shape [..., 3], got ", v.sizes());
  TORCH_CHECK(v.is_floating_point(), name, ": expected a floating point tensor, got ", v.scalar_type());
}

void check_matrix3(const torch::Tensor& R, const char* name) {
  TORCH_CHECK(R.dim() >= 2 && R.size(-1) == 3 && R.size(-2) == 3, name, ": expected shape [..., 3, 3], got ",
              R.sizes());
  TORCH_CHECK(R.is_floating_point(), name, ": expected a floating point tensor, got ", R.scalar_type());
}

// Where a branch is not taken its input is replaced by a harmless value, so that neither branch
// can produce NaN in the forward or the backward pass (NaN * 0 is still NaN).
torch::Tensor safe(const torch::Tensor& value, const torch::Tensor& use, double replacement) {
  return torch::where(use, value, torch::full_like(value, replacement));
}

// Threshold below which a Taylor expansion replaces sin(x)/x and friends.
double small_angle(torch::ScalarType type) { return type == torch::kFloat64 ? 1e-4 : 1e-2; }

}  // namespace

torch::Tensor hat(const torch::Tensor& v) {
  check_vector3(v, "hat(v)");
  const auto x = v.select(-1, 0), y = v.select(-1, 1), z = v.select(-1, 2);
  const auto zero = torch::zeros_like(x);
  return torch::stack({zero, -z, y, z, zero, -x, -y, x, zero}, -1).unflatten(-1, {3, 3});
}

torch::Tensor vee(const torch::Tensor& Omega) {
  check_matrix3(Omega, "vee(Omega)");
  using torch::indexing::Ellipsis;
  return torch::stack({Omega.index({Ellipsis, 2, 1}), Omega.index({Ellipsis, 0, 2}), Omega.index({Ellipsis, 1, 0})}, -1);
}

torch::Tensor so3_exp(const torch::Tensor& omega) {
  check_vector3(omega, "so3_exp(omega)");
  const auto theta_sq = (omega * omega).sum(-1, true).unsqueeze(-1);  // [..., 1, 1]
  const double threshold = small_angle(omega.scalar_type());
  const auto small = theta_sq < threshold * threshold;
  const auto theta_sq_safe = safe(theta_sq, small.logical_not(), 1.0);
  const auto theta = theta_sq_safe.sqrt();
  // A = sin(t)/t, B = (1 - cos(t))/t^2, with their Taylor series near 0.
  const auto A = torch::where(small, 1.0 - theta_sq / 6.0 + theta_sq * theta_sq / 120.0, theta.sin() / theta);
  const auto B = torch::where(small, 0.5 - theta_sq / 24.0 + theta_sq * theta_sq / 720.0,
                              (1.0 - theta.cos()) / theta_sq_safe);
  const auto K = hat(omega);
  const auto eye = torch::eye(3, omega.options()).expand_as(K);
  return eye + A * K + B * torch::matmul(K, K);
}

torch::Tensor rotation_angle(const torch::Tensor& R) {
  check_matrix3(R, "rotation_angle(R)");
  const auto skew = vee(R - R.transpose(-1, -2)) * 0.5;  // sin(theta) * axis
  const auto sin_sq = (skew * skew).sum(-1);
  const auto nonzero = sin_sq > 0;
  const auto sin_theta = torch::where(nonzero, safe(sin_sq, nonzero, 1.0).sqrt(), torch::zeros_like(sin_sq));
  using torch::indexing::Ellipsis;
  const auto trace = R.index({Ellipsis, 0, 0}) + R.index({Ellipsis, 1, 1}) + R.index({Ellipsis, 2, 2});
  return torch::atan2(sin_theta, (trace - 1.0) * 0.5);
}

torch::Tensor so3_log(const torch::Tensor& R) {
  check_matrix3(R, "so3_log(R)");
  using torch::indexing::Ellipsis;
  const auto skew = vee(R - R.transpose(-1, -2)) * 0.5;  // [..., 3], sin(theta) * axis
  const auto theta = rotation_angle(R).unsqueeze(-1);   // [..., 1]
  const auto cos_theta = theta.cos();
  const double threshold = small_angle(R.scalar_type());

  // Generic and small-angle branch: omega = theta / sin(theta) * skew.
  const auto small = theta < threshold;
  const auto theta_safe = safe(theta, small.logical_not(), 1.0);
  const auto factor = torch::where(small, 1.0 + theta * theta / 6.0, theta_safe / theta_safe.sin());
  const auto omega_generic = factor * skew;

  // Near pi sin(theta) vanishes and the skew part loses the axis; the symmetric part keeps it:
  // (R + R^T)/2 = cos(theta) I + (1 - cos(theta)) a a^T.
  const auto near_pi = cos_theta < -0.9;
  const auto one_minus_cos = safe(1.0 - cos_theta, near_pi, 1.0).unsqueeze(-1);  // [..., 1, 1]
  const auto eye = torch::eye(3, R.options());
  const auto outer = ((R + R.transpose(-1, -2)) * 0.5 - cos_theta.unsqueeze(-1) * eye) / one_minus_cos;  // a a^T
  const auto diagonal = outer.diagonal(0, -2, -1);                                                     // [..., 3]
  const auto column = diagonal.argmax(-1, true);                                                       // [..., 1]
  const auto pivot = diagonal.gather(-1, column).clamp_min(1e-12).sqrt();                              // |a_k|
  auto index_shape = outer.sizes().vec();
  index_shape.back() = 1;
  const auto axis_unsigned = outer.gather(-1, column.unsqueeze(-1).expand(index_shape)).squeeze(-1) / pivot;
  const auto sign = torch::where((axis_unsigned * skew).sum(-1, true) < 0, -torch::ones_like(pivot), torch::ones_like(pivot));
  const auto omega_pi = axis_unsigned * sign * theta;

  return torch::where(near_pi, omega_pi, omega_generic);
}

torch::Tensor orthonormalize(const torch::Tensor& R) {
  check_matrix3(R, "orthonormalize(R)");
  const auto svd = torch::linalg_svd(R, false);
  const auto& U = std::get<0>(svd);
  const auto& Vh = std::get<2>(svd);
  const auto det = torch::det(torch::matmul(U, Vh));  // [...]
  auto D = torch::ones(R.sizes().slice(0, R.dim() - 1), R.options());
  D.select(-1, 2).copy_(torch::where(det < 0, -torch::ones_like(det), torch::ones_like(det)));
  return torch::matmul(U * D.unsqueeze(-2), Vh);
}

}  // namespace sfvo
