#pragma once

#include <torch/torch.h>

#include <memory>
#include <optional>

#include "sfvo/dataset/loader.h"
#include "sfvo/dataset/samples.h"
#include "sfvo/model/sfvo_network.h"
#include "sfvo/model/sfvo_objective.h"
#include "sfvo/training/trainable_model.h"

namespace sfvo::experiment {

/// The network inputs of a batch (already on the training device).
model::SfvoInputs network_inputs(const dataset::StereoPairBatch& batch);

/// The batch's dense ground truth as the objective takes it (undefined tensors where it has none).
model::DenseTargets dense_targets(const dataset::StereoPairBatch& batch);

/// The SFVO network as the Trainer sees it: one forward pass and the objective per batch.
/// Freeze groups: backbone = both UniMatch models, head = the confidence head.
class SfvoTrainableModel final : public training::TrainableModel<dataset::StereoPairBatch> {
 public:
  SfvoTrainableModel(model::SfvoNetwork network, model::ObjectiveOptions objective);
  torch::nn::Module& module() override { return *network_; }
  /// Throws std::invalid_argument when a supervised batch has a sample without a pose.
  loss::LossTerms training_step(const dataset::StereoPairBatch& batch) override;
  std::vector<std::string> freeze_prefixes(training::FreezeGroup group) const override;
  void load_unimatch(const std::string& stereo_path, const std::string& flow_path) override;
  model::SfvoNetwork& network() { return network_; }

 private:
  model::SfvoNetwork network_;
  model::ObjectiveOptions objective_;
};

/// The batches of one rank from a PrefetchLoader (sharded by rank), moved to the training device.
class LoaderBatchStream final : public training::BatchStream<dataset::StereoPairBatch> {
 public:
  /// `options.rank`, `options.world_size` shard the data; batch_size is the per-rank batch.
  LoaderBatchStream(std::shared_ptr<const dataset::StereoPairDataset> dataset, const dataset::LoaderOptions& options,
                    const torch::Device& device);
  int64_t batches_per_epoch() const override;
  void start_epoch(int64_t epoch, int64_t first_batch) override;
  std::optional<dataset::StereoPairBatch> next() override;
  int64_t batch_size(const dataset::StereoPairBatch& batch) const override { return batch.size(); }

 private:
  dataset::PrefetchLoader loader_;
  torch::Device device_;
};

/// A batch with every tensor on `device` (non-blocking where the source is pinned).
dataset::StereoPairBatch to_device(const dataset::StereoPairBatch& batch, const torch::Device& device);

}  // namespace sfvo::experiment
