#include "sfvo/training/training_options.h"

#include <stdexcept>

#include "sfvo/core/number_text.h"

namespace sfvo::training {

std::string to_string(MixedPrecision value) {
  switch (value) {
    case MixedPrecision::kBf16: return "bf16";
    case MixedPrecision::kFp16: return "fp16";
    default: return "off";
  }
}
std::string to_string(FreezeGroup value) {
  switch (value) {
    case FreezeGroup::kBackbone: return "backbone";
    case FreezeGroup::kHead: return "head";
    default: return "none";
  }
}
std::string to_string(InitFrom value) {
  switch (value) {
    case InitFrom::kUnimatch: return "unimatch";
    case InitFrom::kSfvo: return "sfvo";
    default: return "none";
  }
}
std::string to_string(SchedulerType value) {
  switch (value) {
    case SchedulerType::kCosine: return "cosine";
    case SchedulerType::kStep: return "step";
    default: return "constant";
  }
}
std::string to_string(ProgressMode value) {
  switch (value) {
    case ProgressMode::kAlways: return "always";
    case ProgressMode::kNever: return "never";
    default: return "auto";
  }
}

void TrainingOptions::validate() const {
  std::string problems;
  auto rule = [&](bool ok, const std::string& key, const std::string& value, const std::string& text) {
    if (!ok) problems += (problems.empty() ? "" : "; ") + ("training." + key + " = " + value + " violates " + text);
  };
  rule(epochs > 0, "epochs", std::to_string(epochs), "> 0");
  rule(batch_size > 0, "batch_size", std::to_string(batch_size), "> 0");
  rule(lr > 0, "lr", number_text(lr), "> 0");
  rule(weight_decay >= 0, "weight_decay", number_text(weight_decay), ">= 0");
  rule(adam_beta1 >= 0 && adam_beta1 < 1, "adam_beta1", number_text(adam_beta1), "0 <= x < 1");
  rule(adam_beta2 >= 0 && adam_beta2 < 1, "adam_beta2", number_text(adam_beta2), "0 <= x < 1");
  rule(adam_eps > 0, "adam_eps", number_text(adam_eps), "> 0");
  rule(grad_clip_norm >= 0, "grad_clip_norm", number_text(grad_clip_norm), ">= 0 (0 disables)");
  rule(device == "auto" || device == "cpu" || device == "cuda" || device.rfind("cuda:", 0) == 0, "device",
       "\"" + device + "\"", "one of \"auto\", \"cpu\", \"cuda\", \"cuda:N\"");
  rule(checkpoint_every_steps >= 0, "checkpoint_every_steps", std::to_string(checkpoint_every_steps), ">= 0");
  rule(max_consecutive_nonfinite > 0, "max_consecutive_nonfinite", std::to_string(max_consecutive_nonfinite), "> 0");
  rule(log_every_steps > 0, "log_every_steps", std::to_string(log_every_steps), "> 0");
  rule(num_workers >= 0, "num_workers", std::to_string(num_workers), ">= 0");
  rule(!output_dir.empty(), "output_dir", "\"\"", "non-empty");
  rule(validate_every_epochs >= 0, "validate_every_epochs", std::to_string(validate_every_epochs), ">= 0");
  if (init.from == InitFrom::kUnimatch) {
    rule(!init.unimatch_stereo.empty(), "init.unimatch_stereo", "\"\"", "non-empty when init.from = \"unimatch\"");
    rule(!init.unimatch_flow.empty(), "init.unimatch_flow", "\"\"", "non-empty when init.from = \"unimatch\"");
  }
  if (init.from == InitFrom::kSfvo) {
    rule(!init.checkpoint.empty(), "init.checkpoint", "\"\"", "non-empty when init.from = \"sfvo\"");
  }
  rule(scheduler.warmup_steps >= 0, "scheduler.warmup_steps", std::to_string(scheduler.warmup_steps), ">= 0");
  rule(scheduler.min_lr >= 0 && scheduler.min_lr <= lr, "scheduler.min_lr", number_text(scheduler.min_lr), "0 <= x <= lr");
  rule(scheduler.step_size_steps > 0, "scheduler.step_size_steps", std::to_string(scheduler.step_size_steps), "> 0");
  rule(scheduler.gamma > 0 && scheduler.gamma <= 1, "scheduler.gamma", number_text(scheduler.gamma), "0 < x <= 1");
  if (!problems.empty()) throw std::invalid_argument(problems);
}

}  // namespace sfvo::training
