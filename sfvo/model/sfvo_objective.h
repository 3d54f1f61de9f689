#pragma once

#include <torch/torch.h>

#include <string>

#include "sfvo/loss/loss_terms.h"
#include "sfvo/loss/sfvo_loss.h"
#include "sfvo/model/sfvo_network.h"

namespace sfvo::model {

/// What the training loss learns from.
enum class Supervision {
  kPose,  ///< ground-truth relative poses: L = L_corr + L_trans + L_rot + L_conf (paper §III-E)
  kSelf,  ///< none (a new rig): L = L_corr + λ·L_photo + L_conf^ref, L_photo warping by the predicted pose and depth
};

std::string to_string(Supervision value);
Supervision supervision_from_string(const std::string& name);  ///< "pose" | "self"; throws naming the value

/// Options of the training objective (config section `loss`).
struct ObjectiveOptions {
  Supervision supervision = Supervision::kPose;
  loss::SfvoLossOptions terms;
  /// λ of the self-supervised photometric term.
  double photometric_weight = 1.0;
  /// λ_epe of the supervised correspondence terms against dense ground truth (synthetic data):
  /// end-point errors at 1/8 of the disparity at t and both flows. An extension beyond the paper
  /// for training UniMatch from random weights; 0 (the default) leaves them out.
  double correspondence_supervision_weight = 0.0;
  /// The global-matching outputs' weight in those terms, relative to the propagated outputs' 1:
  /// UniMatch trains both of its predictions (γ = 0.9 for the first of two), and the propagation
  /// takes the matching output detached, so without this term no loss reaches the matching and
  /// the propagation can only average an untrained correlation. 0 leaves the terms out (every
  /// run before session 38 trained so).
  double correspondence_matching_weight = 0.9;
  /// λ_gain of the flows' gain shortfall against the same dense ground truth (loss::gain_shortfall
  /// at 1/8, both directions): pushes a flow shrunk toward zero out to the true length. An
  /// extension beyond the paper; 0 (the default) leaves it out.
  double flow_gain_weight = 0.0;
  /// Throws std::invalid_argument naming every field that violates its rule.
  void validate() const;
};

/// The confidence-loss inputs of one direction (loss::ConfidenceDirection) from a forward pass and
/// that direction's ground-truth motion (source into target). X_tgt is the target frame's point
/// map sampled at each correspondence's end pixel, valid where both depths are; the Wahba pairs are
/// a = norm(X_src), c = norm((bᵀX̂) b − t_gt) with X̂ = R_gt X_src + t_gt, so a correct match has
/// R_gt a = c. The geometry is detached: these losses teach the weights, not the depth or flow.
/// Shapes: R_gt [B, 3, 3], t_gt [B, 3].
loss::ConfidenceDirection confidence_direction(const DenseDirection& direction, const DenseDirection& target,
                                               const torch::Tensor& flow, const torch::Tensor& w_rotation,
                                               const torch::Tensor& w_translation, const torch::Tensor& R_gt,
                                               const torch::Tensor& t_gt);

/// The supervised loss (paper §III-E) of a forward pass against the ground-truth motion
/// T_next_cur [B, 4, 4] (any float dtype), plus the diagnostics "solver_invalid" (the share of
/// problems the solver flagged) and "valid_fwd"/"valid_bwd" (the share of pixels with a
/// correspondence), logged but not added to the total.
/// Throws c10::Error on shape mismatches.
loss::LossTerms supervised_loss(const SfvoInputs& inputs, const SfvoOutput& output, const torch::Tensor& T_next_cur,
                                const loss::SfvoLossOptions& options = {});

/// The self-supervised loss: L_corr + λ·(L_photo,fwd + L_photo,bwd) + L_conf^ref, where L_photo
/// is the SSIM loss of each left image against the other warped by the rigid flow of the
/// predicted motion and depth (pixels in front of the camera and inside the image).
loss::LossTerms self_supervised_loss(const SfvoInputs& inputs, const SfvoOutput& output,
                                     const ObjectiveOptions& options = {});

/// Dense ground truth of frame t's left image at the input resolution (the synthetic datasets
/// have it). Shapes: disparity [B, 1, H, W], flow_forward (t -> t+1) and flow_backward (t+1 -> t,
/// on frame t+1) [B, 2, H, W], in pixels; the *_valid masks [B, 1, H, W].
struct DenseTargets {
  torch::Tensor disparity, disparity_valid;
  torch::Tensor flow_forward, flow_forward_valid;
  torch::Tensor flow_backward, flow_backward_valid;
};

/// λ_epe · (EPE(disparity_t) + EPE(flow_fwd) + EPE(flow_bwd)) at the network's 1/8 grid, terms
/// "epe/stereo_t", "epe/flow_fwd", "epe/flow_bwd" (loss::reduce_field brings the targets to 1/8),
/// and, recorded beside them but not in total, "epe_zero/<same>": the unweighted error of a zero
/// field, i.e. the targets' mean length. The global-matching outputs (SfvoOutput::*_matching)
/// give "epe/<same>_matching", weighted λ_epe · matching_weight, or recorded only when
/// matching_weight is 0; a field whose matching output is absent is left out.
loss::LossTerms correspondence_supervision_loss(const SfvoOutput& output, const DenseTargets& targets, double weight,
                                                double matching_weight = 0.0);

/// λ_gain · (shortfall(flow_fwd) + shortfall(flow_bwd)) at the network's 1/8 grid
/// (loss::gain_shortfall against the reduced targets), terms "gain_shortfall/flow_fwd" and
/// "gain_shortfall/flow_bwd".
loss::LossTerms flow_gain_loss(const SfvoOutput& output, const DenseTargets& targets, double weight);

/// supervised_loss or self_supervised_loss by options.supervision (T_next_cur unused for kSelf),
/// plus correspondence_supervision_loss when options.correspondence_supervision_weight > 0 and
/// flow_gain_loss when options.flow_gain_weight > 0.
/// Throws std::invalid_argument when either weight is set and `targets` is null or incomplete.
loss::LossTerms objective(const SfvoInputs& inputs, const SfvoOutput& output, const torch::Tensor& T_next_cur,
                          const ObjectiveOptions& options, const DenseTargets* targets = nullptr);

}  // namespace sfvo::model
