#pragma once

#include <torch/torch.h>

#include <utility>
#include <vector>

#include "sfvo/solver/pnp_options.h"

namespace sfvo {

/// 3D-2D correspondences of one temporal direction: 3D points in the source frame, seen along unit
/// bearings in the target frame. Padded entries carry zero weight (or mask = false).
/// Shapes: points, bearings [B, N, 3]; weights and mask [B, N].
struct Correspondences {
  torch::Tensor points;               ///< source-frame 3D points, metres
  torch::Tensor bearings;             ///< target-frame unit bearings (renormalised by the solver)
  torch::Tensor rotation_weights;     ///< w^r in [0, 1]
  torch::Tensor translation_weights;  ///< w^t in [0, 1]; coupled mode: leave undefined (w^r is the shared weight)
  torch::Tensor mask;                 ///< optional, bool: false entries are ignored

  bool defined() const { return points.defined(); }

  /// Dense correspondences weighted by per-pixel confidence maps, as a network hands them to the
  /// solver. Shapes: points, bearings [B, N, 3]; mask [B, N]; maps [B, 1, h, w] with h*w = N
  /// (`translation_map` undefined for a coupled head).
  static Correspondences weighted_by_maps(torch::Tensor points, torch::Tensor bearings, torch::Tensor mask,
                                          const torch::Tensor& rotation_map, const torch::Tensor& translation_map) {
    Correspondences c;
    c.points = std::move(points);
    c.bearings = std::move(bearings);
    c.mask = std::move(mask);
    c.rotation_weights = rotation_map.flatten(1);
    if (translation_map.defined()) c.translation_weights = translation_map.flatten(1);
    return c;
  }
};

/// One batch of pose problems for T_next_cur = (R, t), X_next = R X_cur + t.
struct PnpProblem {
  Correspondences forward;   ///< X_t (frame t) seen along b_{t+1} in frame t+1
  Correspondences backward;  ///< X_{t+1} (frame t+1) seen along b_t in frame t; may be left undefined
};

/// The estimated motion, per problem.
struct PnpSolution {
  torch::Tensor R_next_cur;  ///< [B, 3, 3]
  torch::Tensor t_next_cur;  ///< [B, 3], metres
  /// [B] bool: false where the problem is degenerate (too few weighted correspondences, rotation or
  /// translation unobservable, non-finite result); R and t then hold the warm start (or identity).
  torch::Tensor valid;
  /// (R, t) after each iteration when PnpOptions::record_history is set.
  std::vector<std::pair<torch::Tensor, torch::Tensor>> history;
};

/// The bidirectional decoupled weighted PnP of SFVO (paper §III-D, Algorithm 1), and the coupled
/// weighted least-squares baseline of its ablation. Each iteration of the decoupled solver:
///   rotation:    H = sum w^r_f c_f a_f^T + sum w^r_b c_b a_b^T, R = Procrustes(H), with
///                a_f = norm(X_t), c_f = norm((b_{t+1}^T X^) b_{t+1} - t), X^ = R X_t + t,
///                a_b = b_t, c_b = norm(X_{t+1} - t);
///   translation: t = (A_f + A_b + eps I)^-1 (r_f + r_b), P = I - b b^T,
///                A_f = sum w^t_f P_f, r_f = -sum w^t_f P_f R X_t,
///                A_b = R (sum w^t_b P_b) R^T, r_b = R sum w^t_b P_b R^T X_{t+1}.
/// Differentiable with respect to points, bearings and weights. No NaN or inf leaves it, in the
/// forward or the backward pass; degenerate problems are flagged in PnpSolution::valid.
/// Non-finite entries and points farther than 1e6 m (an overflow guard) are ignored. Each kind of
/// weight is divided by its largest value over both directions first (the solution does not change,
/// float32 stays in range for weights down to 1e-30); a problem whose weights of a kind all fall
/// below 1e-30 has none of that kind.
class PnpSolverImpl : public torch::nn::Module {
 public:
  explicit PnpSolverImpl(const PnpOptions& options = {});

  /// Solves B problems. R_init [B, 3, 3] and t_init [B, 3] warm-start the iterations (at test time
  /// the previous frame's motion) and are the fallback of invalid problems; identity when undefined.
  /// Throws c10::Error naming the argument on shape, dtype or device mismatches.
  PnpSolution forward(const PnpProblem& problem, const torch::Tensor& R_init = {}, const torch::Tensor& t_init = {});

  const PnpOptions& options() const { return options_; }

  /// Whether forward() takes the fused solve (PnpOptions::implementation) for these arguments.
  bool use_fused_solve(const PnpProblem& problem, const torch::Tensor& R_init = {}, const torch::Tensor& t_init = {}) const;

 private:
  PnpOptions options_;
};
TORCH_MODULE(PnpSolver);

}  // namespace sfvo
