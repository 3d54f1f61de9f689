#pragma once

#include <torch/torch.h>

#include "sfvo/loss/loss_terms.h"

namespace sfvo::loss {

/// How L_conf^ref measures a weight's shortfall under the margin.
enum class ReferenceForm {
  /// The paper's: mean ReLU(margin - w). Through a saturated sigmoid its gradient is about w, so
  /// once the weights of a kind have collapsed towards 0 nothing in the loss lifts them again.
  kWeight,
  /// An extension beyond the paper: mean margin·ReLU(log margin - log w), from the head's logits.
  /// It agrees with kWeight to first order just under the margin, and its gradient per logit tends
  /// to margin instead of 0 as the weight does. At the paper's margin its floor forbids the
  /// near-point selection trained heads make, and it trained worse (docs/results.md, session 22).
  kLogWeight,
};

/// Constants of the confidence losses.
struct ConfidenceLossOptions {
  double reference_margin = 0.15;  ///< L_conf^ref pushes every weight up to at least this.
  ReferenceForm reference_form = ReferenceForm::kWeight;
  double weight_epsilon = 1e-8;    ///< Added to sum(w) when normalising the weights.
  double cos_clamp = 1e-7;         ///< Dot products clamp to [-1 + this, 1 - this] so acos' gradient stays finite.
};

/// L_conf^ref = mean over valid correspondences of ReLU(margin - w): keeps the confidences from
/// collapsing to zero. Shapes: w, mask [B, N] (mask > 0 marks valid entries); returns a 0-dim tensor.
torch::Tensor confidence_reference_loss(const torch::Tensor& w, const torch::Tensor& mask,
                                        const ConfidenceLossOptions& options = {});

/// The kLogWeight form of L_conf^ref: mean over valid correspondences of margin·ReLU(log margin - log_w),
/// log_w the log of the weights as the head computes it from its logits (log_sigmoid), so it stays
/// finite and keeps its gradient where w itself underflows to 0. Shapes as above; a margin of 0 gives 0.
torch::Tensor confidence_log_reference_loss(const torch::Tensor& log_w, const torch::Tensor& mask,
                                            const ConfidenceLossOptions& options = {});

/// Adds L_conf^ref of one kind of weight (`kind` "t" or "r") as options.reference_form names it:
/// "<prefix>ref_<kind>" under kWeight; under kLogWeight "<prefix>logref_<kind>" from log_w, with the
/// paper's "<prefix>ref_<kind>" recorded beside it (logged, not in the total). Throws c10::Error,
/// "<caller>: ... needs <needs>, which were not given", when kLogWeight has no log_w.
void add_reference_term(LossTerms& terms, const std::string& prefix, const std::string& kind, const torch::Tensor& w,
                        const torch::Tensor& log_w, const torch::Tensor& mask, const ConfidenceLossOptions& options,
                        const char* caller, const std::string& needs);

/// |t_i - t_gt| per correspondence, with the implicit translation t_i = X_tgt,i - R_gt X_src,i: what
/// L_conf^t weighs. The norm goes through a square clamped at 1e-20, so a correspondence that agrees
/// exactly keeps a finite gradient. Shapes: X_src, X_tgt [B, N, 3]; R_gt [B, 3, 3]; t_gt [B, 3] ->
/// [B, N]. Units: metres.
torch::Tensor translation_residual(const torch::Tensor& X_src, const torch::Tensor& X_tgt, const torch::Tensor& R_gt,
                                   const torch::Tensor& t_gt);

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
  torch::Tensor log_w_translation;  ///< [B, N] their logs from the logits; needed by ReferenceForm::kLogWeight only
  torch::Tensor log_w_rotation;     ///< [B, N]
  torch::Tensor mask;           ///< [B, N] valid correspondences (> 0)
  torch::Tensor X_src;          ///< [B, N, 3] source-frame points from the source depth
  torch::Tensor X_tgt;          ///< [B, N, 3] target-frame points of the matched pixels from the target depth
  torch::Tensor a;              ///< [B, N, 3] Wahba pair, source side
  torch::Tensor c;              ///< [B, N, 3] Wahba pair, target side
  torch::Tensor R_gt;           ///< [B, 3, 3] ground-truth motion of this direction (source into target)
  torch::Tensor t_gt;           ///< [B, 3]
};

/// L_conf for both directions: per direction ref(w_translation) + ref(w_rotation) + L_conf^t + L_conf^r,
/// summed. Terms "<dir>/ref_t", "<dir>/ref_r", "<dir>/trans", "<dir>/rot" for dir = fwd, bwd. Under
/// ReferenceForm::kLogWeight the reference terms are "<dir>/logref_t" and "<dir>/logref_r", and the
/// paper's "<dir>/ref_t", "<dir>/ref_r" are recorded beside them (logged, not in the total), so logs
/// and the collapse watch read the same quantity under both forms.
LossTerms confidence_loss(const ConfidenceDirection& forward, const ConfidenceDirection& backward,
                          const ConfidenceLossOptions& options = {});

}  // namespace sfvo::loss
