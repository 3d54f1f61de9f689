#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sfvo/loss/loss_terms.h"
#include "sfvo/training/training_options.h"

namespace sfvo::training {

/// A network the Trainer can optimise, for batches of type Batch (e.g. dataset::StereoPairBatch).
template <class Batch>
class TrainableModel {
 public:
  virtual ~TrainableModel() = default;
  /// The module whose named_parameters()/named_buffers() are trained and checkpointed.
  virtual torch::nn::Module& module() = 0;
  /// Forward pass and loss of one (per-rank) batch, already on the training device; `total` carries
  /// the graph. A non-finite total is skipped by the trainer, so it may be returned as is.
  virtual loss::LossTerms training_step(const Batch& batch) = 0;
  /// Parameter-name prefixes of a freeze group (e.g. {"stereo.backbone.", "flow.backbone."}).
  /// Throws std::invalid_argument when the model has no such group.
  virtual std::vector<std::string> freeze_prefixes(FreezeGroup group) const {
    throw std::invalid_argument("training.freeze = \"" + to_string(group) + "\": this model defines no such group");
  }
  /// Loads the official UniMatch stereo and flow checkpoints into the module (training.init.from =
  /// "unimatch"). Throws InputError naming the file and key of a mismatch.
  virtual void load_unimatch(const std::string& stereo_path, const std::string& flow_path) {
    throw std::invalid_argument("training.init.from = \"unimatch\": this model has no UniMatch importer");
  }
  /// Moves the module to the training device (and batches there in the stream, not here).
  virtual void to(const torch::Device& device) { module().to(device); }
};

/// The batches of one rank, in an order that is a pure function of (seed, epoch).
template <class Batch>
class BatchStream {
 public:
  virtual ~BatchStream() = default;
  /// Batches per epoch (the same on every rank).
  virtual int64_t batches_per_epoch() const = 0;
  /// Starts epoch `epoch` at batch `first_batch` (non-zero when resuming mid-epoch): the batches
  /// handed out must be those an uninterrupted epoch hands out from that position.
  virtual void start_epoch(int64_t epoch, int64_t first_batch) = 0;
  /// The next batch on the training device, or nullopt at the end of the epoch.
  virtual std::optional<Batch> next() = 0;
  /// Samples in a batch (for samples/s).
  virtual int64_t batch_size(const Batch& batch) const = 0;
};

/// What the Trainer drives: a model and its data, with the batch type erased so that the trainer is
/// compiled once. Made by make_training_task().
class TrainingTask {
 public:
  virtual ~TrainingTask() = default;
  virtual torch::nn::Module& module() = 0;
  virtual std::vector<std::string> freeze_prefixes(FreezeGroup group) const = 0;
  virtual void load_unimatch(const std::string& stereo_path, const std::string& flow_path) = 0;
  virtual void to(const torch::Device& device) = 0;
  virtual int64_t batches_per_epoch() const = 0;
  virtual void start_epoch(int64_t epoch, int64_t first_batch) = 0;
  /// Takes the next batch; false at the end of the epoch.
  virtual bool next_batch() = 0;
  /// Loss of the batch taken last, and its number of samples.
  virtual loss::LossTerms step() = 0;
  virtual int64_t batch_size() const = 0;
};

template <class Batch>
class ModelAndStream final : public TrainingTask {
 public:
  ModelAndStream(TrainableModel<Batch>& model, BatchStream<Batch>& stream) : model_(model), stream_(stream) {}
  torch::nn::Module& module() override { return model_.module(); }
  std::vector<std::string> freeze_prefixes(FreezeGroup group) const override { return model_.freeze_prefixes(group); }
  void load_unimatch(const std::string& stereo, const std::string& flow) override { model_.load_unimatch(stereo, flow); }
  void to(const torch::Device& device) override { model_.to(device); }
  int64_t batches_per_epoch() const override { return stream_.batches_per_epoch(); }
  void start_epoch(int64_t epoch, int64_t first_batch) override { stream_.start_epoch(epoch, first_batch); }
  bool next_batch() override {
    batch_ = stream_.next();
    return batch_.has_value();
  }
  loss::LossTerms step() override { return model_.training_step(*batch_); }
  int64_t batch_size() const override { return batch_ ? stream_.batch_size(*batch_) : 0; }

 private:
  TrainableModel<Batch>& model_;
  BatchStream<Batch>& stream_;
  std::optional<Batch> batch_;
};

/// Couples a model with its batch stream (both must outlive the task).
template <class Batch>
std::unique_ptr<TrainingTask> make_training_task(TrainableModel<Batch>& model, BatchStream<Batch>& stream) {
  return std::make_unique<ModelAndStream<Batch>>(model, stream);
}

/// Metrics of a validation pass, e.g. {"ate_m", 0.8}, {"rpe_trans_m", 0.05}, in the order to log.
using ValidationMetrics = std::vector<std::pair<std::string, double>>;

/// Called by the trainer every `validate_every_epochs` epochs (on every rank: a distributed validator
/// may split the sequences; only rank 0's result is logged). The module is in eval() mode during the
/// call and back in train() mode after it. The SFVO validator runs the odometry over held-out
/// sequences and returns ATE and RPE.
class Validator {
 public:
  virtual ~Validator() = default;
  virtual ValidationMetrics validate(torch::nn::Module& module, int64_t epoch, int64_t step) = 0;
};

}  // namespace sfvo::training
