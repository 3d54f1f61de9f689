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

/// The same rotation without an SVD in the forward pass, so that nothing synchronises with the
/// host (CUDA graphs, no round trip per solver iteration): the unit quaternion of Horn's 4x4
/// matrix K(H) with the largest eigenvalue, by repeated squaring of K shifted to be positive
/// semi-definite (each squaring squares the ratio of the two largest eigenvalues, so 16 of them
/// separate any gap above 1e-4 of the spectrum in float64), and the singular values in closed form
/// from the eigenvalues of H^T H. Its backward pass is procrustes_rotation's (it takes the SVD
/// then; training may synchronise). Where the top eigenvalue is not separated (rank-deficient H,
/// flagged by the singular values), the rotation is a rotation but not unique, as with the SVD.
ProcrustesResult procrustes_rotation_quaternion(const torch::Tensor& H);

}  // namespace sfvo
