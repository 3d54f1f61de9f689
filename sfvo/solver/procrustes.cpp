#include "sfvo/solver/procrustes.h"

#include <torch/autograd.h>

namespace sfvo {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::tensor_list;

class ProcrustesFunction : public torch::autograd::Function<ProcrustesFunction> {
 public:
  static tensor_list forward(AutogradContext* ctx, const torch::Tensor& H) {
    // SVD in float64 whatever the input: 3x3 problems cost nothing, and float32 SVD loses
    // orthogonality for nearly rank-deficient H.
    const auto H64 = H.to(torch::kFloat64);
    auto [U, S, Vh] = torch::linalg_svd(H64, /*full_matrices=*/false);
    const auto det = torch::det(torch::matmul(U, Vh));                                 // [B]
    const auto sign = torch::where(det < 0, -torch::ones_like(det), torch::ones_like(det));  // [B]
    // Fold the determinant correction into U's last column and the last singular value.
    auto flip = torch::ones_like(S);
    flip.select(1, 2).copy_(sign);
    const auto U_prime = U * flip.unsqueeze(1);                      // [B, 3, 3]
    const auto S_prime = S * flip;                                   // [B, 3]
    const auto R = torch::matmul(U_prime, Vh).to(H.scalar_type());  // [B, 3, 3]
    ctx->save_for_backward({U_prime, S_prime, Vh});
    ctx->mark_non_differentiable({S});
    return {R, S.to(H.scalar_type())};
  }

  static tensor_list backward(AutogradContext* ctx, tensor_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const auto& U_prime = saved[0];
    const auto& S_prime = saved[1];
    const auto& Vh = saved[2];
    const auto& grad_R = grad_outputs[0];
    if (!grad_R.defined()) return {torch::Tensor()};
    const auto G = grad_R.to(torch::kFloat64);
    const auto M = torch::matmul(torch::matmul(U_prime.transpose(1, 2), G), Vh.transpose(1, 2));  // U'^T G V
    auto sums = S_prime.unsqueeze(2) + S_prime.unsqueeze(1);                                       // [B, 3, 3]
    // Keep the sign, bound the magnitude away from zero (rank-deficient H; see the header).
    const double floor = 1e-12;
    sums = torch::where(sums.abs() < floor, torch::where(sums < 0, -torch::full_like(sums, floor), torch::full_like(sums, floor)), sums);
    auto inner = (M - M.transpose(1, 2)) / sums;  // zero on the diagonal by construction
    const auto grad_H = torch::matmul(torch::matmul(U_prime, inner), Vh);
    return {grad_H.to(grad_R.scalar_type())};
  }
};

}  // namespace

ProcrustesResult procrustes_rotation(const torch::Tensor& H) {
  TORCH_CHECK(H.dim() == 3 && H.size(1) == 3 && H.size(2) == 3, "procrustes_rotation: expected H [B, 3, 3], got ",
              H.sizes());
  TORCH_CHECK(H.is_floating_point(), "procrustes_rotation: expected a floating point H, got ", H.scalar_type());
  // LAPACK fails to converge on non-finite input (and CUDA's SVD returns NaN): such a problem gets
  // H = 0, whose zero singular values flag the rotation as unobservable.
  const auto finite = torch::isfinite(H).flatten(1).all(1).view({-1, 1, 1});  // [B, 1, 1]
  const auto outputs = ProcrustesFunction::apply(torch::where(finite, H, torch::zeros_like(H)));
  return {outputs[0], outputs[1]};
}

}  // namespace sfvo
