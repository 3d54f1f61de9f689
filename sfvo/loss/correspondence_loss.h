#pragma once

#include <torch/torch.h>

#include "sfvo/loss/loss_terms.h"

namespace sfvo::loss {

/// At which resolution L_corr compares images.
enum class CorrespondenceResolution {
  kFlow,   ///< The flow's (1/8 for UniMatch): images are area-downsampled to it. Cheap; the default.
  kImage,  ///< The images': flow and disparity are bilinearly upsampled and scaled to image pixels.
};

/// Options of L_corr.
struct CorrespondenceLossOptions {
  CorrespondenceResolution resolution = CorrespondenceResolution::kFlow;
  /// Also drop pixels whose 3x3 SSIM window touches an out-of-bounds sample.
  bool erode_mask = true;
};

/// The images and estimated correspondences of one stereo pair of frames (t, t+1).
/// Images [B, C, H, W] in [0, 1]; flow [B, 2, h, w] and disparity [B, 1, h, w] in pixels of (h, w),
/// where (h, w) may be (H, W) or a reduced resolution of the same field of view (H/8, W/8).
struct CorrespondenceInputs {
  torch::Tensor left_t, right_t, left_t1, right_t1;
  torch::Tensor flow_forward;   ///< left t -> left t+1: left_t(x) matches left_t1(x + flow)
  torch::Tensor flow_backward;  ///< left t+1 -> left t
  torch::Tensor disparity_t;    ///< left-view disparity at t: left_t(x) matches right_t(x - d)
  torch::Tensor disparity_t1;   ///< left-view disparity at t+1
};

/// L_corr: the SSIM loss between each reference image and the other image warped onto it by the
/// estimated correspondence, averaged over the pixels whose sample lies inside the image, summed over
/// the four correspondences. Terms: "flow_fwd" (left_t vs warped left_t1), "flow_bwd" (left_t1 vs
/// warped left_t), "stereo_t" (left_t vs warped right_t), "stereo_t1". Empty masks give 0.
LossTerms correspondence_loss(const CorrespondenceInputs& inputs, const CorrespondenceLossOptions& options = {});

/// The SSIM loss of `reference` against `source` warped by `flow` (source(x + flow(x))), at the
/// resolution options.resolution selects, averaged over the pixels whose sample lies inside the
/// image and where `mask` is set (the self-supervised photometric loss warps by the rigid flow of
/// the predicted pose and depth). Shapes: reference, source [B, C, H, W] in [0, 1]; flow [B, 2, h, w]
/// in pixels of (h, w); mask [B, 1, h, w] (> 0 kept) or undefined. Empty masks give 0.
torch::Tensor flow_warp_loss(const torch::Tensor& reference, const torch::Tensor& source, const torch::Tensor& flow,
                             const torch::Tensor& mask, const CorrespondenceLossOptions& options = {});

}  // namespace sfvo::loss
