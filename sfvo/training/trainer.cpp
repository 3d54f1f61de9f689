#include "sfvo/training/trainer.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <sstream>

#include "sfvo/core/atomic_file.h"
#include "sfvo/core/cuda_math.h"
#include "sfvo/core/error.h"
#include "sfvo/core/torch_compat.h"
#include "sfvo/training/checkpoint.h"
#include "sfvo/training/distributed.h"
#include "sfvo/training/lr_schedule.h"
#include "sfvo/training/progress_bar.h"
#include "sfvo/training/stop_signal.h"

namespace sfvo::training {
namespace {

constexpr double kInitialLossScale = 65536.0;
constexpr int64_t kLossScaleGrowthInterval = 2000;

}  // namespace

torch::Device resolve_training_device(const std::string& name, int local) {
  if (name == "cpu") return torch::kCPU;
  if (name == "auto" && !compat::cuda_available()) return torch::kCPU;
  if (name == "auto" || name == "cuda") {
    if (!compat::cuda_available()) throw std::invalid_argument("training.device = \"cuda\": no CUDA device is visible");
    const int count = static_cast<int>(torch::cuda::device_count());
    return torch::Device(torch::kCUDA, static_cast<c10::DeviceIndex>(local % count));
  }
  const torch::Device device(name);  // "cuda:N"
  if (!compat::cuda_available() || device.index() >= static_cast<int>(torch::cuda::device_count())) {
    throw std::invalid_argument("training.device = \"" + name + "\": expected a visible CUDA device, got " +
                                std::to_string(compat::cuda_available() ? torch::cuda::device_count() : 0) + " devices");
  }
  return device;
}

namespace {

std::string format_number(double value) {
  std::ostringstream out;
  out.precision(4);
  out << value;
  return out.str();
}

}  // namespace

std::vector<std::string> freeze_by_prefix(torch::nn::Module& module, const std::vector<std::string>& prefixes) {
  std::vector<std::string> frozen;
  std::vector<bool> used(prefixes.size(), false);
  for (auto& item : module.named_parameters(true)) {
    for (size_t i = 0; i < prefixes.size(); ++i) {
      if (item.key().rfind(prefixes[i], 0) == 0) {
        item.value().set_requires_grad(false);
        frozen.push_back(item.key());
        used[i] = true;
        break;
      }
    }
  }
  for (size_t i = 0; i < prefixes.size(); ++i) {
    if (!used[i]) throw std::invalid_argument("freeze prefix \"" + prefixes[i] + "\" matches no parameter of the model");
  }
  return frozen;
}

Trainer::Trainer(TrainingOptions options, std::string resolved_config, std::shared_ptr<Distributed> distributed)
    : options_(std::move(options)),
      resolved_config_(std::move(resolved_config)),
      distributed_(std::move(distributed)),
      device_(torch::kCPU) {
  options_.validate();
  device_ = resolve_training_device(options_.device, distributed_ ? distributed_->local_rank() : 0);
  if (distributed_) local_batch_size(options_.batch_size, distributed_->world_size());
  if (options_.mixed_precision != MixedPrecision::kOff && !device_.is_cuda()) {
    throw std::invalid_argument("training.mixed_precision = \"" + to_string(options_.mixed_precision) +
                                "\" needs a CUDA device, got " + device_.str());
  }
  if (device_.is_cuda()) configure_cuda_math(options_.tf32);
}

std::string Trainer::checkpoint_path() const { return options_.output_dir + "/checkpoint.pt"; }

TrainResult Trainer::fit(TrainingTask& task, Validator* validator, const std::string& resume_from) {
  ScopedStopSignals signals;
  clear_stop_request();
  const bool main = !distributed_ || distributed_->is_main();
  const int world = distributed_ ? distributed_->world_size() : 1;
  const int rank = distributed_ ? distributed_->rank() : 0;
  TrainResult result;

  task.to(device_);
  torch::nn::Module& module = task.module();
  module.train();
  if (options_.freeze != FreezeGroup::kNone) freeze_by_prefix(module, task.freeze_prefixes(options_.freeze));
  std::vector<torch::Tensor> trainable;
  for (const auto& item : module.named_parameters(true)) {
    if (item.value().requires_grad()) trainable.push_back(item.value());
  }
  if (trainable.empty()) throw std::invalid_argument("the model has no trainable parameters (training.freeze froze all?)");
  torch::optim::AdamW optimizer(trainable, torch::optim::AdamWOptions(options_.lr)
                                               .betas({options_.adam_beta1, options_.adam_beta2})
                                               .eps(options_.adam_eps)
                                               .weight_decay(options_.weight_decay));

  TrainingProgress progress;
  progress.data_seed = options_.seed;
  progress.world_size = world;
  progress.scheduler_type = to_string(options_.scheduler.type);
  progress.resolved_config = resolved_config_;
  progress.loss_scale = options_.mixed_precision == MixedPrecision::kFp16 ? kInitialLossScale : 1.0;
  const bool resumed = !resume_from.empty();
  if (resumed) {
    const TrainingProgress saved = load_checkpoint(resume_from, module, &optimizer, true);
    if (saved.world_size != world) {
      throw_input_error(resume_from, "meta/world_size: expected " + std::to_string(world) +
                                         " (this run's ranks: the data order depends on them), got " +
                                         std::to_string(saved.world_size));
    }
    if (saved.data_seed != options_.seed) {
      throw_input_error(resume_from, "meta/data_seed: expected " + std::to_string(options_.seed) +
                                         " (training.seed: the data order depends on it), got " + std::to_string(saved.data_seed));
    }
    const std::string resolved = progress.resolved_config;
    progress = saved;
    progress.resolved_config = resolved;
    // Only rank 0's generator state is saved; the other ranks continue on streams of their own.
    if (rank > 0) torch::manual_seed(static_cast<uint64_t>(options_.seed + 7919 * rank + progress.iteration));
  } else {
    torch::manual_seed(static_cast<uint64_t>(options_.seed + rank));
    if (options_.init.from == InitFrom::kSfvo) load_checkpoint_weights(options_.init.checkpoint, module, options_.init.prefixes);
    if (options_.init.from == InitFrom::kUnimatch) task.load_unimatch(options_.init.unimatch_stereo, options_.init.unimatch_flow);
  }
  if (distributed_) distributed_->broadcast_module(module);

  std::optional<TrainingLog> log;
  if (main) {
    std::filesystem::create_directories(options_.output_dir);
    write_file_atomically(options_.output_dir + "/config.json", [&](std::ostream& out) { out << resolved_config_ << "\n"; });
    log.emplace(options_.output_dir + "/train_log.jsonl", resumed ? progress.log_lines : -1);
    history_ = log->records();
  } else {
    history_.clear();
  }
  const std::string plot_path = options_.output_dir + "/loss.png";
  auto write_plot = [&] {
    if (main) write_loss_plot(plot_path, history_, options_.output_dir);
  };
  auto save = [&] {
    if (main) {
      progress.log_lines = log->lines();
      save_checkpoint(checkpoint_path(), module, &optimizer, progress);
      write_plot();
    }
    if (distributed_) distributed_->barrier();
    result.checkpoint = checkpoint_path();
  };

  // Every rank stops at the same point: the request reaches one process, the collectives need all.
  auto stop_agreed = [&] {
    torch::Tensor stop = torch::full({1}, stop_requested() ? 1.0 : 0.0, torch::TensorOptions().dtype(torch::kFloat32).device(device_));
    if (distributed_) distributed_->all_reduce_max(stop);
    return stop.item<float>() > 0;
  };
  auto interrupted = [&](const std::string& where) {
    save();
    result.status = TrainStatus::kInterrupted;
    result.message = "stopped by a signal " + where + "; resume with --resume " + checkpoint_path();
    result.steps = progress.step;
    result.iterations = progress.iteration;
    return result;
  };

  const int64_t batches_per_epoch = task.batches_per_epoch();
  const int64_t total_iterations = static_cast<int64_t>(options_.epochs) * batches_per_epoch;
  const LrSchedule schedule(options_.lr, options_.scheduler, total_iterations);
  const bool draw = main && (options_.progress == ProgressMode::kAlways ||
                             (options_.progress == ProgressMode::kAuto && ::isatty(STDERR_FILENO)));
  ProgressBar bar(draw);
  double seconds_per_iteration = std::numeric_limits<double>::quiet_NaN();
  int64_t good_steps_since_growth = 0;
  const at::ScalarType autocast_dtype = options_.mixed_precision == MixedPrecision::kBf16 ? at::kBFloat16 : at::kHalf;

  while (progress.epoch < options_.epochs) {
    if (progress.batch_in_epoch < batches_per_epoch) task.start_epoch(progress.epoch, progress.batch_in_epoch);
    while (progress.batch_in_epoch < batches_per_epoch && task.next_batch()) {
      const auto start = std::chrono::steady_clock::now();
      const double lr = schedule.at(progress.step);
      for (auto& group : optimizer.param_groups()) static_cast<torch::optim::AdamWOptions&>(group.options()).lr(lr);
      optimizer.zero_grad();

      loss::LossTerms terms;
      {
        std::optional<compat::CudaAutocastGuard> autocast;
        if (options_.mixed_precision != MixedPrecision::kOff) autocast.emplace(autocast_dtype);
        terms = task.step();
      }
      TORCH_CHECK(terms.total.defined() && terms.total.numel() == 1,
                  "training_step: expected a scalar total loss, got ",
                  terms.total.defined() ? c10::str(terms.total.sizes()) : std::string("undefined"));
      // One reduction carries the total and the terms: every rank sees the same finiteness decision.
      std::vector<torch::Tensor> values = {terms.total.detach().reshape({}).to(torch::kFloat64)};
      for (const auto& [name, value] : terms.terms) values.push_back(value.detach().reshape({}).to(torch::kFloat64));
      torch::Tensor stats = torch::stack(values);  // [1 + terms]
      if (distributed_) {
        distributed_->all_reduce_sum(stats);
        stats.div_(world);
      }
      stats = stats.cpu();
      const double total = stats[0].item<double>();

      StepRecord record;
      record.iteration = progress.iteration;
      record.epoch = progress.epoch;
      record.total = total;
      record.lr = lr;
      for (size_t i = 0; i < terms.terms.size(); ++i) {
        record.terms.emplace_back(terms.terms[i].first, stats[static_cast<int64_t>(i) + 1].item<double>());
      }
      if (!std::isfinite(total)) {
        record.skipped = true;
        record.skip_reason = "non-finite loss";
      } else {
        const double scale = progress.loss_scale;
        if (options_.mixed_precision == MixedPrecision::kFp16) {
          (terms.total * scale).backward();
        } else {
          terms.total.backward();
        }
        if (distributed_) distributed_->average_gradients(trainable);
        if (scale != 1.0) {
          for (auto& p : trainable) {
            if (p.grad().defined()) p.grad().div_(scale);
          }
        }
        const double max_norm = options_.grad_clip_norm > 0 ? options_.grad_clip_norm : std::numeric_limits<double>::infinity();
        record.grad_norm = torch::nn::utils::clip_grad_norm_(trainable, max_norm);
        if (!std::isfinite(record.grad_norm)) {
          record.skipped = true;
          if (options_.mixed_precision == MixedPrecision::kFp16) {
            record.skip_reason = "fp16 overflow";
            progress.loss_scale = std::max(1.0, progress.loss_scale / 2);
            good_steps_since_growth = 0;
          } else {
            record.skip_reason = "non-finite gradient";
          }
        } else {
          optimizer.step();
          ++progress.step;
          if (options_.mixed_precision == MixedPrecision::kFp16 && ++good_steps_since_growth >= kLossScaleGrowthInterval) {
            progress.loss_scale *= 2;
            good_steps_since_growth = 0;
          }
        }
      }
      const bool counts_as_nonfinite = record.skipped && record.skip_reason != "fp16 overflow";
      progress.consecutive_nonfinite = counts_as_nonfinite ? progress.consecutive_nonfinite + 1 : 0;
      ++progress.iteration;
      ++progress.batch_in_epoch;
      record.step = progress.step;

      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      seconds_per_iteration = std::isnan(seconds_per_iteration) ? seconds : 0.9 * seconds_per_iteration + 0.1 * seconds;
      record.samples_per_s = seconds > 0 ? static_cast<double>(task.batch_size() * world) / seconds : 0.0;
      history_.push_back(record);
      if (main && (record.skipped || record.iteration % options_.log_every_steps == 0)) log->write(record);
      if (main && step_observer_) step_observer_(record);
      if (draw) {
        std::string status = "loss " + format_number(total);
        for (const auto& [name, value] : record.terms) status += " " + name + " " + format_number(value);
        if (record.skipped) status += " [skipped: " + record.skip_reason + "]";
        bar.update(progress.epoch, options_.epochs, progress.batch_in_epoch, batches_per_epoch,
                   record.samples_per_s, seconds_per_iteration * static_cast<double>(total_iterations - progress.iteration), status);
      }

      if (progress.consecutive_nonfinite >= options_.max_consecutive_nonfinite) {
        bar.finish();
        write_plot();
        result.status = TrainStatus::kAborted;
        result.message = std::to_string(progress.consecutive_nonfinite) + " non-finite steps in a row (training.max_consecutive_nonfinite = " +
                         std::to_string(options_.max_consecutive_nonfinite) + "), last at iteration " +
                         std::to_string(record.iteration) + " (" + record.skip_reason + ", total = " + format_number(total) +
                         "); no checkpoint of this state was written" +
                         (std::filesystem::exists(checkpoint_path()) ? "; the last good one is " + checkpoint_path() : "");
        result.steps = progress.step;
        result.iterations = progress.iteration;
        return result;
      }
      if (!record.skipped && options_.checkpoint_every_steps > 0 && progress.step % options_.checkpoint_every_steps == 0) {
        save();
      }
      if (stop_agreed()) {
        bar.finish();
        return interrupted("at step " + std::to_string(progress.step));
      }
    }
    bar.finish();
    if (validator != nullptr && options_.validate_every_epochs > 0 && (progress.epoch + 1) % options_.validate_every_epochs == 0) {
      module.eval();
      ValidationMetrics metrics;
      {
        torch::NoGradGuard no_grad;
        metrics = validator->validate(module, progress.epoch, progress.step);
      }
      module.train();
      // A stop during the validation cuts it short (a run whose time is up must not wait for it):
      // its metrics are of part of the sequences and are not logged. The checkpoint has the epoch's
      // batches all done, so a resumed run validates this epoch again.
      if (stop_agreed()) return interrupted("in the validation after epoch " + std::to_string(progress.epoch));
      if (main) log->write_validation(progress.epoch, progress.step, metrics);
    }
    ++progress.epoch;
    progress.batch_in_epoch = 0;
  }
  save();
  result.status = TrainStatus::kCompleted;
  result.steps = progress.step;
  result.iterations = progress.iteration;
  result.message = "completed " + std::to_string(options_.epochs) + " epochs (" + std::to_string(progress.step) +
                   " steps); checkpoint " + checkpoint_path();
  return result;
}

}  // namespace sfvo::training
