#pragma once

#include <torch/torch.h>

#include "sfvo/loss/loss_terms.h"

namespace sfvo::loss {

/// Constants of the confidence losses.
struct ConfidenceLossOptions {
  double reference_margin = 0.15;  ///< L_conf^ref pushes every weight up to at least this.
  double weight_epsilon = 1e-8;    ///< Added to sum(w) when normalising the weights.
  double cos_clamp = 1e-7;         ///< Dot products clamp to [-1 + this, 1 - this] so acos' gradient stays finite.
};

/// L_conf^ref = mean over valid correspondences of ReLU(margin - w): keeps the confidences from
/// collapsing to zero. Shapes: w, mask [B, N] (mask > 0 marks valid entries); returns a 0-dim tensor.
torch::Tensor confidence_reference_loss(const torch::Tensor& w, const torch::Tensor& mask,
                                        const ConfidenceLossOptions& options = {});

/// L_conf^t = mean over the batch of log(1 + sum_i wbar_i |t_i - t_gt|), with the implicit
/// per-correspondence translation t_i = X_tgt,i - R_gt X_src,i and wbar = w mask / (sum w mask + eps).
/// Frames: (R_gt, t_gt) map the source frame into the target frame (X_tgt = R_gt X_src + t_gt); for
/// the backward direction pass the inverse motion and the points of that direction.
/// Shapes: w, mask [B, N]; X_src, X_tgt [B, N, 3]; R_gt [B, 3, 3]; t_gt [B, 3]. Units: metres.
torch::Tensor confidence_translation_loss(const torch::Tensor& w, const torch::Tensor& mask, const torch::Tensor& X_src,
                                          const torch::Tensor& X_tgt, const torch::Tensor& R_gt,
                                          const torch::Tensor& t_gt, const ConfidenceLossOptions& options = {});

/// L_conf^r = mean over the batch of sum_i wbar_i acos(clamp((R_gt a_i)^T c_i)), the angle by which
/// the ground-truth rotation misses each of the solver's Wahba pairs (a_i, c_i).
/// Shapes: w, mask [B, N]; a, c [B, N, 3] unit vectors; R_gt [B, 3, 3]. Units: radians.
torch::Tensor confidence_rotation_loss(const torch::Tensor& w, const torch::Tensor& mask, const torch::Tensor& a,
                                       const torch::Tensor& c, const torch::Tensor& R_gt,
                                       const ConfidenceLossOptions& options = {});

/// What the confidence losses need of one direction (t -> t+1 or t+1 -> t) of the bidirectional solver.
struct ConfidenceDirection {
  torch::Tensor w_translation;  ///< [B, N] weights of the translation solve
  torch::Tensor w_rotation;     ///< [B, N] weights of the rotation (Wahba) solve
  torch::Tensor mask;           ///< [B, N] valid correspondences (> 0)
  torch::Tensor X_src;          ///< [B, N, 3] source-frame points from the source depth
  torch::Tensor X_tgt;          ///< [B, N, 3] target-frame points of the matched pixels from the target depth
  torch::Tensor a;              ///< [B, N, 3] Wahba pair, source side
  torch::Tensor c;              ///< [B, N, 3] Wahba pair, target side
  torch::Tensor R_gt;           ///< [B, 3, 3] ground-truth motion of this direction (source into target)
  torch::Tensor t_gt;           ///< [B, 3]
};

/// L_conf for both directions: per direction ref(w_translation) + ref(w_rotation) + L_conf^t + L_conf^r,
/// summed. Terms "<dir>/ref_t", "<dir>/ref_r", "<dir>/trans", "<dir>/rot" for dir = fwd, bwd.
LossTerms confidence_loss(const ConfidenceDirection& forward, const ConfidenceDirection& backward,
                          const ConfidenceLossOptions& options = {});

}  // namespace sfvo::loss
