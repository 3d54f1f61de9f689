#pragma once

#include <torch/torch.h>

namespace sfvo::loss {

/// A dense field at a reduced resolution and where it is defined.
struct ReducedField {
  torch::Tensor values;  ///< [B, C, H/f, W/f], in pixels of the reduced resolution
  torch::Tensor valid;   ///< [B, 1, H/f, W/f] bool
};

/// The ground truth a 1/f network output is compared with: the mean of each f x f block's valid
/// values, divided by f (pixel units of the reduced grid, whose pixel centres are the blocks'
/// centres), valid where at least `min_valid_share` of the block is. Non-finite values count as
/// invalid. Shapes: field [B, C, H, W] (H, W multiples of f), valid [B, 1, H, W] (bool or 0/1).
ReducedField reduce_field(const torch::Tensor& field, const torch::Tensor& valid, int64_t factor,
                          double min_valid_share = 0.5);

/// Mean end-point error ‖prediction − target‖₂ over the valid pixels (0 when none is), the
/// supervised correspondence loss of the synthetic pretraining stage (an extension beyond the
/// paper, whose L_corr is self-supervised). Shapes: prediction, target [B, C, h, w]; valid
/// [B, 1, h, w]. Units: pixels of (h, w).
torch::Tensor end_point_error(const torch::Tensor& prediction, const torch::Tensor& target, const torch::Tensor& valid);

/// Per sample of [B, C, h, w] fields: Σ w p·t and Σ w t·t over its cells ([B] each), with w
/// [B, 1, h, w] (0 where a cell does not count). Their ratio is the share of the target the
/// prediction carries along it, its gain: gain_shortfall's per sample, experiment::field_gain's
/// over a whole field.
struct GainSums {
  torch::Tensor along, length;
};
GainSums gain_sums(const torch::Tensor& prediction, const torch::Tensor& target, const torch::Tensor& weight);

/// Under this Σ w t·t (a hundredth of a pixel, squared, at the field's grid) a target has no
/// length to measure a gain against: nothing moves, or nothing has weight.
constexpr double kMinGainLength = 1e-4;

/// Mean over the samples of |1 − g_b|, where g_b = Σ p·t / Σ t·t over sample b's valid pixels is the
/// share of the target the prediction carries along it (experiment::field_gain's, per sample).
/// The end-point error does not see a field shrunk toward zero as such, and a shrunk flow gives
/// short translations (session 37); this term does. Samples whose target has no length (under
/// kMinGainLength) are left out; 0, still differentiable, when every sample is. Another
/// extension beyond the paper. Shapes as end_point_error's.
torch::Tensor gain_shortfall(const torch::Tensor& prediction, const torch::Tensor& target, const torch::Tensor& valid);

}  // namespace sfvo::loss
