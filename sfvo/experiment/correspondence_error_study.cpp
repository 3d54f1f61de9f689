#include "sfvo/experiment/correspondence_error_study.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>

#include "sfvo/core/error.h"
#include "sfvo/eval/statistics.h"
#include "sfvo/experiment/sfvo_task.h"
#include "sfvo/loss/flow_supervision.h"
#include "sfvo/model/sfvo_objective.h"

namespace sfvo::experiment {
namespace {

struct CellErrors {
  double weighted = NAN, weighted_zero = NAN;  // NaN when no valid cell has weight
  double outliers = NAN, zero_outliers = NAN;  // NaN when no cell is valid
  double gain = NAN, weighted_gain = NAN;
};

// The errors of `prediction` and of a zero field against `field` at the prediction's grid, over
// the cells where the target is valid: weighted by `weight` [1, 1, h, w] (a weighted mean of
// nothing is not 0), and the share of cells off by more than kOutlierCells.
CellErrors cell_errors(const torch::Tensor& prediction, const torch::Tensor& field, const torch::Tensor& valid,
                       const torch::Tensor& weight) {
  const int64_t factor = field.size(2) / prediction.size(2);
  const auto target = loss::reduce_field(field.to(prediction.scalar_type()), valid, factor);
  const auto valid_cells = target.valid.to(weight.scalar_type());
  const auto error = (prediction - target.values).norm(2, 1, /*keepdim=*/true);
  const auto zero = target.values.norm(2, 1, /*keepdim=*/true);
  CellErrors out;
  const double count = valid_cells.sum().item<double>();
  if (count > 0) {
    out.outliers = (valid_cells * error.gt(kOutlierCells)).sum().item<double>() / count;
    out.zero_outliers = (valid_cells * zero.gt(kOutlierCells)).sum().item<double>() / count;
  }
  const auto w = weight * valid_cells;
  const double mass = w.sum().item<double>();
  if (mass > 1e-12) {
    out.weighted = (w * error).sum().item<double>() / mass;
    out.weighted_zero = (w * zero).sum().item<double>() / mass;
  }
  out.gain = field_gain(prediction, target.values, target.valid, torch::ones_like(weight));
  out.weighted_gain = field_gain(prediction, target.values, target.valid, weight);
  return out;
}

double mean_of(const std::vector<double>& values) {
  // A plain mean: NaN stays visible, which a sort for a median must not see.
  return std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
}

}  // namespace

double field_gain(const torch::Tensor& prediction, const torch::Tensor& target, const torch::Tensor& valid,
                  const torch::Tensor& weight) {
  const auto sums = loss::gain_sums(prediction.to(torch::kFloat64), target.to(torch::kFloat64),
                                    weight.to(torch::kFloat64) * valid.to(torch::kFloat64));
  // Over the whole field: the samples' sums pooled.
  const double along = sums.along.sum().item<double>(), length = sums.length.sum().item<double>();
  if (!(length > loss::kMinGainLength)) return NAN;
  return along / length;
}

CorrespondenceErrorStudy study_correspondence_error(model::SfvoNetwork network, const dataset::StereoPairDataset& pairs,
                                                    size_t count, const std::string& sequence_name,
                                                    const torch::Device& device) {
  count = count == 0 ? pairs.size() : std::min(count, pairs.size());
  if (count == 0) throw InputError(sequence_name + ": expected at least one frame pair, got none");
  // Each field after UniMatch's propagation (what the solver gets), then the global matching's
  // output that the propagation averages.
  constexpr int kFields = 6;
  const char* names[kFields] = {"stereo_t",          "flow_fwd",          "flow_bwd",
                                "stereo_t_matching", "flow_fwd_matching", "flow_bwd_matching"};
  std::vector<double> errors[kFields], zero[kFields], weighted[kFields], weighted_zero[kFields], outliers[kFields],
      zero_outliers[kFields], gain[kFields], weighted_gain[kFields];
  CorrespondenceErrorStudy study;
  study.sequence = sequence_name;
  study.pairs = count;
  torch::NoGradGuard no_grad;
  for (size_t k = 0; k < count; ++k) {
    const auto batch = to_device(dataset::collate({pairs.get(k, 0)}), device);
    if (!batch.disparity.defined() || !batch.flow_fw.defined() || !batch.flow_bw.defined()) {
      throw InputError(sequence_name + ": pair " + std::to_string(k) +
                       " has no dense ground truth (disparity and flow both ways; sfvo_synth data has it)");
    }
    study.height = batch.left.size(2);
    study.width = batch.left.size(3);
    auto inputs = network_inputs(batch);
    inputs.solve = false;
    const auto out = network->forward(inputs);
    const auto terms = model::correspondence_supervision_loss(out, dense_targets(batch), 1.0);
    const auto& maps = out.confidence;
    const bool decoupled = maps.translation_forward.defined();
    const torch::Tensor weights[3] = {decoupled ? maps.translation_forward : maps.rotation_forward,
                                      decoupled ? maps.translation_forward : maps.rotation_forward,
                                      decoupled ? maps.translation_backward : maps.rotation_backward};
    const torch::Tensor* predictions[kFields] = {&out.disparity_t,          &out.flow_forward,
                                                 &out.flow_backward,        &out.disparity_t_matching,
                                                 &out.flow_forward_matching, &out.flow_backward_matching};
    const torch::Tensor* fields[3][2] = {{&batch.disparity, &batch.disparity_valid},
                                         {&batch.flow_fw, &batch.flow_fw_valid},
                                         {&batch.flow_bw, &batch.flow_bw_valid}};
    for (int f = 0; f < kFields; ++f) {
      const int g = f % 3;  // the target and weight of a matching field are its propagated field's
      errors[f].push_back(terms.term(std::string("epe/") + names[f]).item<double>());
      zero[f].push_back(terms.term(std::string("epe_zero/") + names[g]).item<double>());
      const auto cells = cell_errors(*predictions[f], *fields[g][0], *fields[g][1], weights[g]);
      weighted[f].push_back(cells.weighted);
      weighted_zero[f].push_back(cells.weighted_zero);
      outliers[f].push_back(cells.outliers);
      zero_outliers[f].push_back(cells.zero_outliers);
      gain[f].push_back(cells.gain);
      weighted_gain[f].push_back(cells.weighted_gain);
    }
  }
  for (int f = 0; f < kFields; ++f) {
    const auto error = eval::compute_statistics(errors[f]), zero_error = eval::compute_statistics(zero[f]);
    FieldError e;
    e.field = names[f];
    e.mean = error.mean;
    e.median = error.median;
    e.zero_mean = zero_error.mean;
    e.zero_median = zero_error.median;
    size_t below = 0;
    for (size_t k = 0; k < count; ++k) below += errors[f][k] < zero[f][k] ? 1 : 0;
    e.beats_zero_share = static_cast<double>(below) / static_cast<double>(count);
    e.weighted_mean = mean_of(weighted[f]);
    e.weighted_zero_mean = mean_of(weighted_zero[f]);
    e.outlier_share = mean_of(outliers[f]);
    e.zero_outlier_share = mean_of(zero_outliers[f]);
    e.gain = mean_of(gain[f]);
    e.weighted_gain = mean_of(weighted_gain[f]);
    e.pair_errors = errors[f];
    e.pair_zero_errors = zero[f];
    study.fields.push_back(e);
  }
  return study;
}

}  // namespace sfvo::experiment
