#pragma once

#include <torch/torch.h>

namespace sfvo {

/// The rotation that solves Wahba's problem for the attitude profile matrix H = sum_i w_i c_i a_i^T,
/// i.e. argmax_R sum_i w_i c_i^T R a_i = U diag(1, 1, det(U V^T)) V^T for H = U S V^T.
struct ProcrustesResult {
  torch::Tensor R;                ///< [B, 3, 3], differentiable w.r.t. H
  torch::Tensor singular_values;  ///< [B, 3], descending, not differentiable (for validity checks)
};

/// Solves Wahba's problem by SVD. The backward pass is the closed-form derivative of the rotation
/// (not of U, S, V separately): dR = U' Omega V^T with Omega_ij = (M_ij - M_ji) / (s'_i + s'_j),
/// s' the singular values with the determinant sign folded into the last. It depends on sums of
/// singular values only, so repeated singular values, which make the generic SVD backward divide
/// by zero, are harmless; the sums are clamped away from 0 for rank-deficient H, where R is not
/// unique anyway and the caller flags the problem as invalid.
/// Shapes: H [B, 3, 3], finite (the caller sanitises its inputs).
ProcrustesResult procrustes_rotation(const torch::Tensor& H);

}  // namespace sfvo
