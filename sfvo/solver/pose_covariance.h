#pragma once

#include <torch/torch.h>

#include "sfvo/solver/pnp.h"

namespace sfvo {

/// First-order uncertainty of a solved pose.
struct PoseCovariance {
  /// [B, 6, 6], order (rotation phi, translation t) of the left perturbation
  /// R <- exp(phi^) R, t <- t + dt used by the coupled solver. Units: rad², rad·m, m². Zero where invalid.
  torch::Tensor covariance;
  /// [B]: the weighted residual variance s² = sum w |r|² / (2 n - 6), m² (object space).
  torch::Tensor residual_variance;
  /// [B] bool: at least 4 weighted correspondences and a positive definite H.
  torch::Tensor valid;
};

/// The Gauss-Newton covariance of T_next_cur = (R, t) at a solution: with the object-space
/// residuals r_f = P_f (R X_t + t) (forward) and r_b = P_b R^T (X_{t+1} - t) (backward),
/// P = I - b b^T, their Jacobians J as in the coupled solver and H = sum w J^T J, it returns
/// s² H^-1 with s² the weighted residual variance over 2 n - 6 degrees of freedom (each residual
/// lies in the 2D plane orthogonal to its bearing). The weights are read as relative precisions:
/// w = rotation_weights (the decoupled solver's two weights have no single noise model, so callers
/// pass the correspondence confidence there). Not differentiated (evaluated under NoGradGuard).
/// Shapes: as PnpProblem; R [B, 3, 3], t [B, 3].
PoseCovariance pose_covariance(const PnpProblem& problem, const torch::Tensor& R_next_cur,
                               const torch::Tensor& t_next_cur);

}  // namespace sfvo
