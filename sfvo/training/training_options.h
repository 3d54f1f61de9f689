#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sfvo::training {

/// Reduced-precision forward passes (CUDA only): autocast to bfloat16, or to float16 with dynamic
/// loss scaling. Parameters, optimizer state and the loss stay float32.
enum class MixedPrecision { kOff, kBf16, kFp16 };

/// Which parameters fine-tuning keeps fixed; the model maps a group to parameter-name prefixes.
enum class FreezeGroup { kNone, kBackbone, kHead };

/// Where the initial weights come from before training starts (a resumed run ignores it).
enum class InitFrom { kNone, kUnimatch, kSfvo };

enum class SchedulerType { kConstant, kCosine, kStep };

/// When the progress bar is drawn on stderr: only on a terminal, always, or never.
enum class ProgressMode { kAuto, kAlways, kNever };

struct InitOptions {
  InitFrom from = InitFrom::kNone;
  /// Official UniMatch checkpoints (.pth) of the stereo and the flow model (from = unimatch).
  std::string unimatch_stereo;
  std::string unimatch_flow;
  /// One of our checkpoints (from = sfvo): only its model/ weights are used.
  std::string checkpoint;
  /// from = sfvo: load only the module's parameters and buffers whose names start with one of these
  /// (e.g. "flow." for the UniMatch of a pretraining run under a new head); empty: all of them.
  std::vector<std::string> prefixes;
};

/// Learning rate as a function of the optimizer step s (0-based), after a linear warmup from 0.
struct SchedulerOptions {
  SchedulerType type = SchedulerType::kConstant;
  int64_t warmup_steps = 0;
  /// cosine: lr decays from lr to min_lr over the run's total steps.
  double min_lr = 0.0;
  /// step: lr is multiplied by gamma every step_size_steps steps.
  int64_t step_size_steps = 10000;
  double gamma = 0.5;
};

/// Options of a training run (docs/training.md lists every key with its rule).
struct TrainingOptions {
  int epochs = 10;
  /// The global batch: samples per optimizer step, summed over all ranks.
  int batch_size = 4;
  /// AdamW (the paper's optimizer and learning rate).
  double lr = 1e-4;
  double weight_decay = 1e-4;
  double adam_beta1 = 0.9;
  double adam_beta2 = 0.999;
  double adam_eps = 1e-8;
  /// Clip the global gradient norm to this (0 disables clipping).
  double grad_clip_norm = 1.0;
  MixedPrecision mixed_precision = MixedPrecision::kOff;
  /// CUDA: TensorFloat-32 matrix products and convolutions for the float32 parts (sfvo/core/cuda_math.h).
  bool tf32 = true;
  /// Seeds torch's generators and the data order; a run is a function of its config and seed.
  int64_t seed = 42;
  /// "auto" (cuda when visible, else cpu), "cpu", "cuda" or "cuda:N".
  std::string device = "auto";
  /// Checkpoint every this many optimizer steps (0: only at the end and on a signal).
  int64_t checkpoint_every_steps = 1000;
  /// A non-finite loss skips its step; this many in a row abort the run (K).
  int max_consecutive_nonfinite = 5;
  /// Write a log record every this many steps (1: every step).
  int log_every_steps = 1;
  ProgressMode progress = ProgressMode::kAuto;
  /// Data loader worker threads.
  int num_workers = 4;
  /// Checkpoints, logs, the loss plot and the resolved config go here.
  std::string output_dir = "runs/default";
  InitOptions init;
  FreezeGroup freeze = FreezeGroup::kNone;
  /// Run validation every this many epochs (0: never).
  int validate_every_epochs = 1;
  SchedulerOptions scheduler;

  /// Throws std::invalid_argument naming every field ("training.<key> = <value> violates <rule>")
  /// that breaks its rule, joined with "; ".
  void validate() const;
};

std::string to_string(MixedPrecision value);
std::string to_string(FreezeGroup value);
std::string to_string(InitFrom value);
std::string to_string(SchedulerType value);
std::string to_string(ProgressMode value);

}  // namespace sfvo::training
