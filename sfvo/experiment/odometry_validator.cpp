#include "sfvo/experiment/odometry_validator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <utility>

#include "sfvo/core/error.h"
#include "sfvo/eval/evaluation.h"
#include "sfvo/experiment/correspondence_error_study.h"
#include "sfvo/training/distributed.h"
#include "sfvo/training/stop_signal.h"

namespace sfvo::experiment {

namespace {

class InProcessNetwork final : public pipeline::CorrespondenceNetwork {
 public:
  explicit InProcessNetwork(model::SfvoNetwork network) : network_(std::move(network)) {}

  pipeline::StereoState stereo(const torch::Tensor& left, const torch::Tensor& right) override {
    const auto match = network_->match_stereo(left, right);
    return {match.disparity, match.features, network_->flow_features(left)};
  }

  pipeline::NetworkFields pair(const pipeline::NetworkInputs& in, const pipeline::StereoState& t,
                               const pipeline::StereoState& t1) override {
    model::SfvoInputs inputs;
    inputs.left_t = in.left_t;
    inputs.left_t1 = in.left_t1;
    inputs.intrinsics = in.intrinsics;
    inputs.baseline_m = in.baseline_m;
    inputs.flow_features_t = t.flow_features;
    inputs.flow_features_t1 = t1.flow_features;
    inputs.solve = false;
    const auto out = network_->forward_with_stereo(inputs, {t.disparity, t.features}, {t1.disparity, t1.features});
    pipeline::NetworkFields f;
    f.disparity_t = out.disparity_t;
    f.disparity_t1 = out.disparity_t1;
    f.flow_forward = out.flow_forward;
    f.flow_backward = out.flow_backward;
    f.intrinsics = out.intrinsics;
    f.rotation_forward = out.confidence.rotation_forward;
    f.translation_forward = out.confidence.translation_forward;
    f.rotation_backward = out.confidence.rotation_backward;
    f.translation_backward = out.confidence.translation_backward;
    return f;
  }

 private:
  model::SfvoNetwork network_;
};

bool has_dense_ground_truth(const dataset::StereoSequence& sequence) {
  const auto dense =
      sequence.dense_ground_truth(0, dataset::DenseGroundTruth::kDisparity | dataset::DenseGroundTruth::kFlowForward);
  return dense.disparity.has_value() && dense.flow_fw.has_value();
}

}  // namespace

std::shared_ptr<pipeline::CorrespondenceNetwork> in_process_network(model::SfvoNetwork network) {
  return std::make_shared<InProcessNetwork>(std::move(network));
}

OdometryValidator::OdometryValidator(model::SfvoNetwork network,
                                     std::vector<std::shared_ptr<const dataset::StereoSequence>> sequences,
                                     OdometryValidatorOptions options, int rank, int world_size)
    : network_(std::move(network)), options_(std::move(options)) {
  const auto [begin, end] = training::shard_range(static_cast<int64_t>(sequences.size()), rank, world_size);
  for (int64_t i = begin; i < end; ++i) sequences_.push_back(sequences[static_cast<size_t>(i)]);
  options_.correspondences.validate();
  options_.odometry.validate();
}

training::ValidationMetrics OdometryValidator::validate(torch::nn::Module& module, int64_t epoch, int64_t step) {
  (void)module;  // the network_ handle is this module
  (void)epoch;
  (void)step;
  training::ValidationMetrics metrics;
  double ate = 0.0, rpe_t = 0.0, rpe_r = 0.0;
  int evaluated = 0;
  // Per key: the sum over the sequences that measured it, and how many did (a gain or a step
  // scale is left out where it is undefined), for the means logged after the sequences.
  std::map<std::string, std::pair<double, int>> sums;
  auto add_sequence_metric = [&](const std::string& sequence_name, const std::string& key, double value) {
    if (!std::isfinite(value)) return;
    metrics.emplace_back(sequence_name + "/" + key, value);
    sums[key].first += value;
    ++sums[key].second;
  };
  for (const auto& sequence : sequences_) {
    // A stop request cuts the validation short; the Trainer then logs none of it.
    if (training::stop_requested()) return metrics;
    const size_t n = options_.max_frames > 0 ? std::min(options_.max_frames, sequence->size()) : sequence->size();
    if (n < 2) continue;
    if (options_.correspondence_samples && has_dense_ground_truth(*sequence)) {
      const dataset::StereoPairDataset pairs({sequence}, *options_.correspondence_samples);
      const auto study = study_correspondence_error(network_, pairs, n - 1, sequence->name(),
                                                    options_.correspondences.device);
      for (const auto& field : study.fields) {
        // The gain: a flow shrunk toward zero makes short steps even where its error is low.
        for (const auto& [kind, value] : {std::pair{"epe/", field.mean}, std::pair{"epe_zero/", field.zero_mean},
                                          std::pair{"gain/", field.gain}}) {
          add_sequence_metric(sequence->name(), kind + field.field, value);
        }
      }
    }
    pipeline::Odometry odometry(options_.odometry, std::make_unique<pipeline::NetworkCorrespondences>(
                                                       in_process_network(network_), options_.correspondences));
    const Eigen::Isometry3d start = sequence->has_ground_truth(0) ? sequence->T_w_c(0) : Eigen::Isometry3d::Identity();
    odometry.reset(0, start);
    eval::Trajectory estimate, truth;
    auto add = [&](size_t i, const Eigen::Isometry3d& pose) {
      if (!sequence->has_ground_truth(i)) return;
      estimate.T_w_c.push_back(pose);
      truth.T_w_c.push_back(sequence->T_w_c(i));
    };
    add(0, start);
    for (size_t i = 1; i < n; ++i) {
      if (training::stop_requested()) return metrics;
      add(i, odometry.step(*sequence).T_w_c);
    }
    if (truth.size() < 2) continue;
    eval::EvaluationResult result;
    try {
      result = eval::evaluate_trajectories(truth, sequence->name() + " ground truth", estimate,
                                           sequence->name() + " validation estimate");
    } catch (const InputError& e) {
      // An early network can return the fallback identity for every pair, whose positions span no
      // plane: the alignment is undefined. That is a result of the run, not a reason to stop it.
      std::fprintf(stderr, "validation: %s: %s\n", sequence->name().c_str(), e.what());
      metrics.emplace_back(sequence->name() + "/degenerate", 1.0);
      continue;
    }
    metrics.emplace_back(sequence->name() + "/ate_m", result.ate_m.rmse);
    metrics.emplace_back(sequence->name() + "/rpe_trans_m", result.rpe_translation_m.rmse);
    metrics.emplace_back(sequence->name() + "/rpe_rot_deg", result.rpe_rotation_deg.rmse);
    if (result.rpe_translation_scale.share.count > 0) {
      add_sequence_metric(sequence->name(), "step_scale", result.rpe_translation_scale.share.median);
    }
    ate += result.ate_m.rmse;
    rpe_t += result.rpe_translation_m.rmse;
    rpe_r += result.rpe_rotation_deg.rmse;
    ++evaluated;
  }
  if (evaluated > 0) {
    metrics.emplace_back("ate_m", ate / evaluated);
    metrics.emplace_back("rpe_trans_m", rpe_t / evaluated);
    metrics.emplace_back("rpe_rot_deg", rpe_r / evaluated);
  }
  for (const auto& [key, sum] : sums) metrics.emplace_back(key, sum.first / sum.second);
  return metrics;
}

}  // namespace sfvo::experiment
