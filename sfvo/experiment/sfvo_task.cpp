#include "sfvo/experiment/sfvo_task.h"

#include <stdexcept>

#include "sfvo/model/unimatch_import.h"

namespace sfvo::experiment {

model::SfvoInputs network_inputs(const dataset::StereoPairBatch& batch) {
  model::SfvoInputs in;
  in.left_t = batch.left;
  in.right_t = batch.right;
  in.left_t1 = batch.left_next;
  in.right_t1 = batch.right_next;
  in.intrinsics = batch.intrinsics;
  in.baseline_m = batch.baseline_m;
  return in;
}

model::DenseTargets dense_targets(const dataset::StereoPairBatch& batch) {
  model::DenseTargets targets;
  targets.disparity = batch.disparity;
  targets.disparity_valid = batch.disparity_valid;
  targets.flow_forward = batch.flow_fw;
  targets.flow_forward_valid = batch.flow_fw_valid;
  targets.flow_backward = batch.flow_bw;
  targets.flow_backward_valid = batch.flow_bw_valid;
  return targets;
}

SfvoTrainableModel::SfvoTrainableModel(model::SfvoNetwork network, model::ObjectiveOptions objective)
    : network_(std::move(network)), objective_(std::move(objective)) {
  objective_.validate();
}

loss::LossTerms SfvoTrainableModel::training_step(const dataset::StereoPairBatch& batch) {
  if (objective_.supervision == model::Supervision::kPose && !batch.pose_valid.all().item<bool>()) {
    throw std::invalid_argument("loss.supervision = \"pose\": a training batch has a sample without a ground-truth pose (" +
                                (batch.sequences.empty() ? std::string("?") : batch.sequences.front()) +
                                "); use sequences with poses or loss.supervision = \"self\"");
  }
  const auto inputs = network_inputs(batch);
  const auto output = network_->forward(inputs);
  const auto targets = dense_targets(batch);
  return model::objective(inputs, output, batch.T_next_cur, objective_, &targets);
}

std::vector<std::string> SfvoTrainableModel::freeze_prefixes(training::FreezeGroup group) const {
  if (group == training::FreezeGroup::kBackbone) return network_->unimatch_prefixes();
  if (group == training::FreezeGroup::kHead) return network_->head_prefixes();
  return {};
}

void SfvoTrainableModel::load_unimatch(const std::string& stereo_path, const std::string& flow_path) {
  model::load_unimatch_weights(*network_, stereo_path, flow_path);
}

dataset::StereoPairBatch to_device(const dataset::StereoPairBatch& batch, const torch::Device& device) {
  dataset::StereoPairBatch out = batch;
  for (torch::Tensor* t : {&out.left, &out.right, &out.left_next, &out.right_next, &out.intrinsics, &out.baseline_m,
                           &out.T_next_cur, &out.pose_valid, &out.disparity, &out.disparity_valid, &out.depth,
                           &out.depth_valid, &out.flow_fw, &out.flow_fw_valid, &out.flow_bw, &out.flow_bw_valid}) {
    if (t->defined()) *t = t->to(device, /*non_blocking=*/t->is_pinned());
  }
  return out;
}

LoaderBatchStream::LoaderBatchStream(std::shared_ptr<const dataset::StereoPairDataset> dataset,
                                     const dataset::LoaderOptions& options, const torch::Device& device)
    : loader_(std::move(dataset), options), device_(device) {}

int64_t LoaderBatchStream::batches_per_epoch() const { return static_cast<int64_t>(loader_.batches_per_epoch()); }

void LoaderBatchStream::start_epoch(int64_t epoch, int64_t first_batch) { loader_.start_epoch(epoch, first_batch); }

std::optional<dataset::StereoPairBatch> LoaderBatchStream::next() {
  auto batch = loader_.next();
  if (!batch) return std::nullopt;
  return to_device(*batch, device_);
}

}  // namespace sfvo::experiment
