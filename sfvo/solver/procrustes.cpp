#include "sfvo/solver/procrustes.h"

#include <torch/autograd.h>

#include <cmath>
#include <limits>
#include <tuple>

namespace sfvo {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::tensor_list;

// dR -> dH for R = U' V^T (see the header): U', S' with the determinant sign folded in, float64.
torch::Tensor rotation_gradient(const torch::Tensor& U_prime, const torch::Tensor& S_prime, const torch::Tensor& Vh,
                                const torch::Tensor& grad_R) {
  const auto G = grad_R.to(torch::kFloat64);
  const auto M = torch::matmul(torch::matmul(U_prime.transpose(1, 2), G), Vh.transpose(1, 2));  // U'^T G V
  auto sums = S_prime.unsqueeze(2) + S_prime.unsqueeze(1);                                       // [B, 3, 3]
  // Keep the sign, bound the magnitude away from zero (rank-deficient H; see the header).
  const double floor = 1e-12;
  sums = torch::where(sums.abs() < floor, torch::where(sums < 0, -torch::full_like(sums, floor), torch::full_like(sums, floor)), sums);
  auto inner = (M - M.transpose(1, 2)) / sums;  // zero on the diagonal by construction
  const auto grad_H = torch::matmul(torch::matmul(U_prime, inner), Vh);
  return grad_H.to(grad_R.scalar_type());
}

// The SVD of H with the determinant correction folded into U's last column and the last singular
// value: R = U' V^T.
std::tuple<torch::Tensor, torch::Tensor, torch::Tensor> folded_svd(const torch::Tensor& H64) {
  auto [U, S, Vh] = torch::linalg_svd(H64, /*full_matrices=*/false);
  const auto det = torch::det(torch::matmul(U, Vh));                                       // [B]
  const auto sign = torch::where(det < 0, -torch::ones_like(det), torch::ones_like(det));  // [B]
  auto flip = torch::ones_like(S);
  flip.select(1, 2).copy_(sign);
  return {U * flip.unsqueeze(1), S * flip, Vh};
}

class ProcrustesFunction : public torch::autograd::Function<ProcrustesFunction> {
 public:
  static tensor_list forward(AutogradContext* ctx, const torch::Tensor& H) {
    // SVD in float64 whatever the input: 3x3 problems cost nothing, and float32 SVD loses
    // orthogonality for nearly rank-deficient H.
    const auto H64 = H.to(torch::kFloat64);
    auto [U_prime, S_prime, Vh] = folded_svd(H64);
    const auto S = S_prime.abs();  // the singular values themselves
    const auto R = torch::matmul(U_prime, Vh).to(H.scalar_type());  // [B, 3, 3]
    ctx->save_for_backward({U_prime, S_prime, Vh});
    ctx->mark_non_differentiable({S});
    return {R, S.to(H.scalar_type())};
  }

  static tensor_list backward(AutogradContext* ctx, tensor_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    if (!grad_outputs[0].defined()) return {torch::Tensor()};
    return {rotation_gradient(saved[0], saved[1], saved[2], grad_outputs[0])};
  }
};


// Singular values of H [B, 3, 3] (float64), descending, from the eigenvalues of H^T H in closed form
// (the trigonometric solution of the symmetric cubic): element-wise work only.
torch::Tensor singular_values_closed_form(const torch::Tensor& H) {
  const auto G = torch::matmul(H.transpose(1, 2), H);
  auto g = [&](int64_t i, int64_t j) { return G.select(1, i).select(1, j); };
  const auto q = (g(0, 0) + g(1, 1) + g(2, 2)) / 3.0;
  const auto p1 = g(0, 1).square() + g(0, 2).square() + g(1, 2).square();
  const auto p2 = (g(0, 0) - q).square() + (g(1, 1) - q).square() + (g(2, 2) - q).square() + 2.0 * p1;
  const auto p = (p2 / 6.0).sqrt();
  const auto spread = p > 0;
  const auto p_safe = torch::where(spread, p, torch::ones_like(p));
  auto b = [&](int64_t i, int64_t j) { return (g(i, j) - (i == j ? q : torch::zeros_like(q))) / p_safe; };
  const auto det_b = b(0, 0) * (b(1, 1) * b(2, 2) - b(1, 2) * b(2, 1)) - b(0, 1) * (b(1, 0) * b(2, 2) - b(1, 2) * b(2, 0)) +
                     b(0, 2) * (b(1, 0) * b(2, 1) - b(1, 1) * b(2, 0));
  const auto phi = torch::acos((det_b / 2.0).clamp(-1.0, 1.0)) / 3.0;
  const auto e1 = torch::where(spread, q + 2.0 * p * torch::cos(phi), q);
  const auto e3 = torch::where(spread, q + 2.0 * p * torch::cos(phi + 2.0 * M_PI / 3.0), q);
  const auto e2 = 3.0 * q - e1 - e3;
  return torch::stack({e1, e2, e3}, 1).clamp_min(0.0).sqrt();
}

// The rotation maximising tr(R^T H): the top eigenvector of Horn's K(H), whose quadratic form is
// q^T K q = tr(R(q)^T H) for R(q) = (w^2 - |v|^2) I + 2 v v^T + 2 w [v]x.
torch::Tensor horn_rotation(const torch::Tensor& H) {
  const int64_t B = H.size(0);
  auto h = [&](int64_t i, int64_t j) { return H.select(1, i).select(1, j); };
  const auto trace = h(0, 0) + h(1, 1) + h(2, 2);
  const auto d = torch::stack({h(1, 2) - h(2, 1), h(2, 0) - h(0, 2), h(0, 1) - h(1, 0)}, 1);  // [B, 3]
  const auto eye3 = torch::eye(3, H.options()).expand({B, 3, 3});
  const auto lower = H + H.transpose(1, 2) - trace.view({B, 1, 1}) * eye3;                     // [B, 3, 3]
  const auto top = torch::cat({trace.view({B, 1}), -d}, 1).unsqueeze(1);                       // [B, 1, 4]
  const auto K = torch::cat({top, torch::cat({-d.unsqueeze(2), lower}, 2)}, 1);                // [B, 4, 4]
  // |eigenvalues of K| <= s1 + s2 + s3 <= sqrt(3) |H|_F: the shift makes K positive semi-definite,
  // so its top eigenvalue is also the one of largest magnitude.
  const auto tiny = std::numeric_limits<double>::min();
  const auto frobenius = [&](const torch::Tensor& X) { return X.square().sum({1, 2}, true).sqrt(); };
  const auto eye4 = torch::eye(4, H.options()).expand({B, 4, 4});
  auto P = K + std::sqrt(3.0) * frobenius(H) * eye4;
  P = P / (frobenius(P) + tiny);
  for (int i = 0; i < 16; ++i) {
    P = torch::bmm(P, P);
    P = P / (frobenius(P) + tiny);
  }
  // P is now q q^T up to scale: its column with the largest diagonal entry is q times q_j.
  const auto column = P.diagonal(0, 1, 2).argmax(1);                                           // [B]
  const auto picked = P.gather(2, column.view({B, 1, 1}).expand({B, 4, 1})).squeeze(2);        // [B, 4]
  const auto length = picked.norm(2, 1, true);
  auto identity = torch::zeros_like(picked);
  identity.select(1, 0).fill_(1.0);
  const auto quat = torch::where(length > tiny, picked / length.clamp_min(tiny), identity);    // [B, 4]
  const auto w = quat.select(1, 0).view({B, 1, 1});
  const auto v = quat.narrow(1, 1, 3);                                                          // [B, 3]
  const auto x = v.select(1, 0), y = v.select(1, 1), z = v.select(1, 2), zero = torch::zeros_like(x);
  const auto skew = torch::stack({zero, -z, y, z, zero, -x, -y, x, zero}, 1).view({B, 3, 3});
  return (w.square() - v.square().sum(1).view({B, 1, 1})) * eye3 + 2.0 * v.unsqueeze(2) * v.unsqueeze(1) +
         2.0 * w * skew;
}

class QuaternionProcrustesFunction : public torch::autograd::Function<QuaternionProcrustesFunction> {
 public:
  static tensor_list forward(AutogradContext* ctx, const torch::Tensor& H) {
    const auto H64 = H.to(torch::kFloat64);
    const auto S = singular_values_closed_form(H64);
    const auto R = horn_rotation(H64).to(H.scalar_type());
    ctx->save_for_backward({H64});
    ctx->mark_non_differentiable({S});
    return {R, S.to(H.scalar_type())};
  }

  static tensor_list backward(AutogradContext* ctx, tensor_list grad_outputs) {
    if (!grad_outputs[0].defined()) return {torch::Tensor()};
    // The same rotation as the SVD's, so the same derivative; the SVD runs only here.
    const auto [U_prime, S_prime, Vh] = folded_svd(ctx->get_saved_variables()[0]);
    return {rotation_gradient(U_prime, S_prime, Vh, grad_outputs[0])};
  }
};

// LAPACK fails to converge on non-finite input (and CUDA's SVD returns NaN): such a problem gets
// H = 0, whose zero singular values flag the rotation as unobservable.
torch::Tensor finite_or_zero(const torch::Tensor& H, const char* caller) {
  TORCH_CHECK(H.dim() == 3 && H.size(1) == 3 && H.size(2) == 3, caller, ": expected H [B, 3, 3], got ", H.sizes());
  TORCH_CHECK(H.is_floating_point(), caller, ": expected a floating point H, got ", H.scalar_type());
  const auto finite = torch::isfinite(H).flatten(1).all(1).view({-1, 1, 1});  // [B, 1, 1]
  return torch::where(finite, H, torch::zeros_like(H));
}

}  // namespace

ProcrustesResult procrustes_rotation(const torch::Tensor& H) {
  const auto outputs = ProcrustesFunction::apply(finite_or_zero(H, "procrustes_rotation"));
  return {outputs[0], outputs[1]};
}

ProcrustesResult procrustes_rotation_quaternion(const torch::Tensor& H) {
  const auto outputs = QuaternionProcrustesFunction::apply(finite_or_zero(H, "procrustes_rotation_quaternion"));
  return {outputs[0], outputs[1]};
}

}  // namespace sfvo
