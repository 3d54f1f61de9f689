#pragma once

#include <torch/torch.h>

#include "sfvo/loss/confidence_loss.h"
#include "sfvo/loss/correspondence_loss.h"
#include "sfvo/loss/loss_terms.h"

namespace sfvo::loss {

/// Options of the full SFVO training loss.
struct SfvoLossOptions {
  CorrespondenceLossOptions correspondence;
  ConfidenceLossOptions confidence;
  /// λ_t and λ_r of L_trans and L_rot. The paper sums the terms unweighted (1, 1): an L1 error in
  /// metres beside a geodesic one in radians, which on driving data are about 20 times apart, so
  /// the rotation term steers training little. Other weights are an extension beyond the paper.
  double translation_weight = 1.0;
  double rotation_weight = 1.0;
};

/// Everything the SFVO loss compares: the estimated correspondences with their images, the solved
/// forward motion (frame t into t+1) against ground truth, and the solver's confidence inputs.
struct SfvoLossInputs {
  CorrespondenceInputs correspondence;
  torch::Tensor R_pred;  ///< [B, 3, 3] estimated rotation of T_t1_t
  torch::Tensor t_pred;  ///< [B, 3] estimated translation of T_t1_t, metres
  torch::Tensor R_gt;    ///< [B, 3, 3]
  torch::Tensor t_gt;    ///< [B, 3]
  ConfidenceDirection confidence_forward;
  ConfidenceDirection confidence_backward;  ///< with the inverse ground-truth motion (t+1 into t)
};

/// L = L_corr + λ_t·L_trans + λ_r·L_rot + L_conf. Terms: "corr/<flow_fwd|flow_bwd|stereo_t|stereo_t1>",
/// "trans", "rot" (weighted), "conf/<fwd|bwd>/<ref_t|ref_r|trans|rot>"; total is their sum.
LossTerms sfvo_loss(const SfvoLossInputs& inputs, const SfvoLossOptions& options = {});

}  // namespace sfvo::loss
