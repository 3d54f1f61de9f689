#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "sfvo/training/trainable_model.h"
#include "sfvo/training/training_log.h"
#include "sfvo/training/training_options.h"

namespace sfvo::training {

class Distributed;

/// How fit() ended. The library never exits: the program maps this to its exit code.
enum class TrainStatus {
  kCompleted,    ///< every epoch ran; final checkpoint written
  kInterrupted,  ///< SIGINT/SIGTERM (or request_stop()): checkpoint written after the current step
  kAborted,      ///< max_consecutive_nonfinite non-finite steps in a row; no checkpoint of that state
};

struct TrainResult {
  TrainStatus status = TrainStatus::kCompleted;
  int64_t steps = 0;       ///< optimizer steps taken in the whole run
  int64_t iterations = 0;  ///< batches consumed in the whole run
  std::string message;     ///< one line for the user (the abort reason, where the checkpoint is)
  std::string checkpoint;  ///< the checkpoint written last ("" if none)
};

/// Trains a TrainingTask with AdamW: LR schedule, gradient clipping, freezing by name prefix,
/// optional CUDA mixed precision, non-finite step skipping, checkpoints every N steps / at the end /
/// on a signal, resume, JSONL log, loss plot, progress bar, validation hook, and data parallelism
/// over a Distributed group (rank 0 writes every file).
/// Files in options.output_dir: checkpoint.pt (latest), train_log.jsonl, loss.png.
class Trainer {
 public:
  /// `resolved_config` is the run's whole config as JSON text (stored in every checkpoint).
  /// `distributed` may be null (one process). Throws std::invalid_argument for invalid options.
  Trainer(TrainingOptions options, std::string resolved_config, std::shared_ptr<Distributed> distributed = nullptr);

  /// Runs (or, with `resume_from` a checkpoint path, continues) the run. `validator` may be null.
  /// Throws InputError for a bad checkpoint or init file, std::invalid_argument for a freeze group
  /// that matches no parameter; numerical failure is reported through the result, not thrown.
  TrainResult fit(TrainingTask& task, Validator* validator = nullptr, const std::string& resume_from = "");

  /// Called with each step's record (terms averaged over ranks) on the rank that writes the log,
  /// after the step: for watches that warn about a run going wrong.
  using StepObserver = std::function<void(const StepRecord&)>;
  void set_step_observer(StepObserver observer) { step_observer_ = std::move(observer); }

  /// The records of this run (including those before a resume), as written to the log.
  const std::vector<StepRecord>& history() const { return history_; }
  /// The device the run uses ("auto" resolved; with CUDA and several ranks, cuda:<local rank>).
  torch::Device device() const { return device_; }
  std::string checkpoint_path() const;

 private:
  TrainingOptions options_;
  std::string resolved_config_;
  std::shared_ptr<Distributed> distributed_;
  torch::Device device_;
  std::vector<StepRecord> history_;
  StepObserver step_observer_;
};

/// The device of training.device = `name` ("auto", "cpu", "cuda", "cuda:N") for the rank with
/// this local rank (CUDA ranks take cuda:<local rank mod devices>). Throws std::invalid_argument
/// when it names a CUDA device that is not visible.
torch::Device resolve_training_device(const std::string& name, int local_rank = 0);

/// The parameters whose names start with any of `prefixes` (all of them: frozen ones are excluded
/// from the optimizer and get requires_grad false). Throws std::invalid_argument naming a prefix that
/// matches no parameter (a typo would otherwise silently train everything).
std::vector<std::string> freeze_by_prefix(torch::nn::Module& module, const std::vector<std::string>& prefixes);

}  // namespace sfvo::training
