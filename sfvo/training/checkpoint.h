#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace sfvo::training {

/// Where a run stands, as saved in a checkpoint beside the weights and optimizer state.
struct TrainingProgress {
  int64_t step = 0;            ///< optimizer steps taken (skipped batches do not count)
  int64_t epoch = 0;           ///< the epoch in progress (0-based)
  int64_t batch_in_epoch = 0;  ///< batches of that epoch consumed (taken or skipped)
  int64_t iteration = 0;       ///< batches consumed since the start of the run
  int64_t consecutive_nonfinite = 0;
  double loss_scale = 1.0;     ///< fp16 dynamic loss scale
  int64_t data_seed = 0;       ///< the data order is a function of (data_seed, epoch)
  int64_t world_size = 1;
  int64_t log_lines = 0;       ///< lines of train_log.jsonl written before the checkpoint
  std::string scheduler_type = "constant";
  std::string resolved_config;  ///< the run's resolved config as JSON text
};

/// The checkpoint format (docs/training.md "Checkpoint layout"): a torch::serialize archive
/// (torch::save) holding four dictionaries by value type, each keyed by slash paths:
///   "strings":  meta/format = "sfvo-checkpoint", meta/torch_version, config/resolved,
///               optimizer/type = "adamw", scheduler/type
///   "integers": meta/version = 1, meta/step, meta/epoch, meta/batch_in_epoch, meta/iteration,
///               meta/consecutive_nonfinite, meta/data_seed, meta/world_size, meta/log_lines, scheduler/step,
///               optimizer/<param name>/step
///   "floats":   meta/loss_scale
///   "tensors":  model/<parameter or buffer name>, optimizer/<param name>/exp_avg | exp_avg_sq |
///               max_exp_avg_sq, rng/torch_cpu, rng/cuda/<device index>
/// Tensors are stored on the CPU; the parameter names are those of module.named_parameters().
constexpr int64_t kCheckpointVersion = 1;

/// Writes a checkpoint atomically (temporary file, fsync, rename). The optimizer may be null (a
/// weights-only checkpoint). Throws InputError naming the path when it cannot be written.
void save_checkpoint(const std::string& path, const torch::nn::Module& module,
                     const torch::optim::AdamW* optimizer, const TrainingProgress& progress);

/// Restores a checkpoint written by save_checkpoint: the module's parameters and buffers (every
/// one must be present with its shape), the optimizer's per-parameter state (if `optimizer` is not
/// null), the RNG states, and the progress. Nothing is changed unless every check passes.
/// Throws InputError("<path>: <key>: expected ..., got ...") for a missing key, a wrong shape or
/// dtype, a key the module does not have, or a file that is not an sfvo checkpoint.
TrainingProgress load_checkpoint(const std::string& path, torch::nn::Module& module, torch::optim::AdamW* optimizer,
                                 bool restore_rng = true);

/// Copies only the model/ weights of a checkpoint into `module` (training.init.from = "sfvo").
/// `path` may also be an exported model (sfvo_export, e.g. the shipped one): its weights, float16
/// ones widened to float32, stand in for the checkpoint's. Same checks as load_checkpoint. With
/// `prefixes`, only the module's entries whose names start with one of them are loaded (each must
/// be there with its shape) and the checkpoint's other entries are ignored; a prefix that selects
/// nothing is an error.
void load_checkpoint_weights(const std::string& path, torch::nn::Module& module,
                             const std::vector<std::string>& prefixes = {});

/// Every entry of a checkpoint, by dictionary, after the format and version checks (for importers
/// and tools that read a checkpoint without the module it came from, e.g. its resolved config).
struct CheckpointContents {
  std::map<std::string, std::string> strings;
  std::map<std::string, int64_t> integers;
  std::map<std::string, double> floats;
  std::map<std::string, torch::Tensor> tensors;
};
/// Throws InputError naming the path for a file that is not an sfvo checkpoint of this version.
CheckpointContents read_checkpoint(const std::string& path);

/// load_checkpoint_weights from contents that read_checkpoint returned for `path`, so that a caller
/// that needs the contents too reads the file once. Errors name `path`.
void load_checkpoint_weights(const CheckpointContents& contents, const std::string& path, torch::nn::Module& module,
                             const std::vector<std::string>& prefixes = {});

/// The torch CPU generator state, and CUDA's when CUDA is available (for checkpoints).
struct RngState {
  torch::Tensor cpu;
  std::vector<torch::Tensor> cuda;  ///< one per visible device
};
RngState capture_rng_state();
void restore_rng_state(const RngState& state);

}  // namespace sfvo::training
