#pragma once

#include <cstdint>

#include "sfvo/training/training_options.h"

namespace sfvo::training {

/// The learning rate as a pure function of the optimizer step, so that its "state" is the step:
/// linear warmup from 0 over warmup_steps, then constant, cosine from lr to min_lr at total_steps,
/// or lr * gamma^floor(s / step_size_steps).
class LrSchedule {
 public:
  LrSchedule(double lr, const SchedulerOptions& options, int64_t total_steps);
  double at(int64_t step) const;

 private:
  double lr_;
  SchedulerOptions options_;
  int64_t total_steps_;
};

}  // namespace sfvo::training
