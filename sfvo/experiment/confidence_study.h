#pragma once

#include <torch/torch.h>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <cstdint>
#include <optional>
#include <string>

#include "sfvo/dataset/samples.h"
#include "sfvo/model/sfvo_network.h"

namespace sfvo::experiment {

/// Where the ground-truth forward flow departs by more than `threshold_px` from the rigid flow that
/// the ground-truth depth and camera motion give: the pixels of independently moving objects.
/// Pixels whose point lands behind the next camera are not marked.
/// Shapes: depth [1, 1, H, W] (metres), flow [1, 2, H, W] (pixels), intrinsics [1, 4] (fx, fy, cx,
/// cy), T_next_cur [1, 4, 4] -> [1, 1, H, W] bool.
torch::Tensor moving_pixels(const torch::Tensor& depth, const torch::Tensor& flow, const torch::Tensor& intrinsics,
                            const torch::Tensor& T_next_cur, double threshold_px = 1.0);

/// The mean of a weight map over two pixel sets, accumulated over pairs, and their ratio a / b.
struct WeightRatio {
  double sum_a = 0, sum_b = 0;
  int64_t n_a = 0, n_b = 0;
  /// Shapes: weights, in_a, in_b [1, 1, h, w]; in_a, in_b bool.
  void add(const torch::Tensor& weights, const torch::Tensor& in_a, const torch::Tensor& in_b);
  double mean_a() const;  ///< NaN when set a was empty in every pair
  double mean_b() const;
  double ratio() const { return mean_a() / mean_b(); }
};

/// What L_conf^t sees of the translation weights on one sequence: the residual |t_i - t_gt| of each
/// correspondence (t_i = X_tgt - R_gt X_src under the network's own depth and flow, as the loss
/// computes it), split into moving and static cells, and what the weights make of it. Means over
/// the pairs with at least one valid correspondence; NaN when there were none. A pair whose
/// weights are all 0 has no weighted residual and no effective share: those two means are NaN.
struct TranslationResiduals {
  WeightRatio moving_static;  ///< mean residual on moving cells (a) and static ones (b), metres
  WeightRatio static_near_far;  ///< mean residual on the nearer (a) and farther (b) static cells, metres
  double weighted_sum = 0;    ///< sum over pairs of sum_i wbar_i r_i, the loss's inner sum
  double uniform_sum = 0;     ///< sum over pairs of the plain mean residual
  double effective_share_sum = 0;  ///< sum over pairs of (sum w)^2 / (sum w^2) / N_valid
  double moving_mass = 0, total_mass = 0;  ///< translation weight on moving cells, and on all valid cells
  size_t pairs = 0;
  /// Shapes: weights, residual, valid, moving, near [1, 1, h, w]; valid, moving, near bool (near:
  /// the nearer half of the cells, by depth).
  void add(const torch::Tensor& weights, const torch::Tensor& residual, const torch::Tensor& valid,
           const torch::Tensor& moving, const torch::Tensor& near);
  double weighted() const;         ///< mean over pairs of sum_i wbar_i r_i, metres
  double uniform() const;          ///< mean over pairs of the plain mean residual, metres
  double effective_share() const;  ///< 1: every valid cell weighs the same; 1/N: one cell carries it all
  double moving_share() const;     ///< of the translation weight, the part on moving cells
};

/// What a confidence head does on a sequence with dense ground truth (paper Figs. 6-7): whether far
/// points get more rotation weight and near points more translation weight (the farther and nearer
/// halves of each pair's valid static 1/8 pixels, split at their median depth), and whether moving
/// objects get less weight than the static scene. Forward maps only.
struct ConfidenceStudy {
  std::string sequence;
  size_t pairs = 0;
  size_t pairs_with_moving_pixels = 0;  ///< pairs with at least one moving 1/8 pixel
  double moving_pixel_share = 0;        ///< of the full-resolution pixels, mean over the pairs
  WeightRatio rotation_far_near, rotation_moving_static;
  bool decoupled = false;  ///< a head with translation maps; the translation ratios are unset otherwise
  WeightRatio translation_near_far, translation_moving_static;
  TranslationResiduals translation_residuals;  ///< decoupled heads only, as the ratios above

  /// The figures as sfvo_confidence_maps writes them.
  nlohmann::json to_json() const;
};

/// Runs `network` (no solve) on the first `count` pairs of `pairs` and accumulates the study;
/// when `drawn` is set, also draws that pair (it may lie beyond `count`): the left image, the
/// ground-truth depth and the forward maps, moving objects outlined, each panel at twice the
/// network's input size, stacked. Throws InputError naming `sequence_name` for a pair without dense
/// ground truth (depth and forward flow) or an empty range.
ConfidenceStudy study_confidence(model::SfvoNetwork network, const dataset::StereoPairDataset& pairs, size_t count,
                                 const std::string& sequence_name, std::optional<size_t> drawn = std::nullopt,
                                 cv::Mat* drawing = nullptr);

}  // namespace sfvo::experiment
