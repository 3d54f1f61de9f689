#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "sfvo/dataset/samples.h"
#include "sfvo/model/sfvo_network.h"

namespace sfvo::experiment {

/// One field's end-point error at the network's 1/8 grid over a sequence's pairs, beside the error
/// a zero field would score there (the ground truth's mean length): on slow motion, such as
/// EuRoC-like sequences at a reduced size, the flow at 1/8 is a fraction of a pixel, and an error
/// that looks small can be no better than predicting no motion at all.
struct FieldError {
  /// "stereo_t", "flow_fwd" or "flow_bwd"; with "_matching", the same before UniMatch's propagation
  std::string field;
  double mean = 0.0, median = 0.0;   ///< of the per-pair mean errors, pixels at 1/8
  double zero_mean = 0.0, zero_median = 0.0;
  double beats_zero_share = 0.0;     ///< pairs whose error is below their zero-field error
  /// Both errors again, each cell weighted by the confidence head's translation weight of its
  /// direction (forward for stereo_t; the rotation weight of a coupled head), mean over the pairs:
  /// the error of the cells the solver listens to, which a plain mean can hide. NaN when some
  /// pair's valid cells carry no weight at all.
  double weighted_mean = 0.0, weighted_zero_mean = 0.0;
  /// Share of the valid cells whose error is over kOutlierCells (mean over the pairs), and a zero
  /// field's: a mean error can be a few cells gone far astray (a wrong match in the global
  /// correlation) or every cell a little off, and the two need different mending.
  double outlier_share = 0.0, zero_outlier_share = 0.0;
  /// How much of the true field the prediction carries along it (field_gain, mean over the pairs),
  /// plain and weighted as above: under 1, the field is shrunk toward zero, and a pose solved
  /// from flow shrunk so comes out with too short a translation (session 37: an error that a lower
  /// mean end-point error can hide). NaN when some pair has no motion to measure or no weight.
  double gain = 0.0, weighted_gain = 0.0;
  /// Each pair's mean error and zero-field error, in pair order.
  std::vector<double> pair_errors, pair_zero_errors;
};

/// An outlier cell is off by more than this many pixels of the 1/8 grid (8 px at full size).
constexpr double kOutlierCells = 1.0;

/// The least-squares factor g that makes g * target closest to `prediction` over the cells where
/// `valid` is set, each weighted by `weight`: sum(w p.t) / sum(w t.t). Fields [N, C, h, w], valid
/// and weight [N, 1, h, w]. NaN when the weighted target has no length (nothing moves, or no weight).
double field_gain(const torch::Tensor& prediction, const torch::Tensor& target, const torch::Tensor& valid,
                  const torch::Tensor& weight);

struct CorrespondenceErrorStudy {
  std::string sequence;
  size_t pairs = 0;
  int64_t height = 0, width = 0;  ///< the input size the network ran at
  std::vector<FieldError> fields;  ///< stereo_t, flow_fwd, flow_bwd, then the same three _matching
};

/// Runs `network` on the first `count` pairs of `pairs` (0: all) and measures its disparity and
/// both flows against the pairs' dense ground truth, with the same end-point error that
/// loss.correspondence_supervision_weight trains (model::correspondence_supervision_loss).
/// The network runs on `device`, where it must already be.
/// Throws InputError naming `sequence_name` when a pair has no dense ground truth (only sfvo_synth
/// data has it) or there are no pairs.
CorrespondenceErrorStudy study_correspondence_error(model::SfvoNetwork network, const dataset::StereoPairDataset& pairs,
                                                    size_t count, const std::string& sequence_name,
                                                    const torch::Device& device = torch::kCPU);

}  // namespace sfvo::experiment
