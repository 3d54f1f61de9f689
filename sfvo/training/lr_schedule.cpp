#include "sfvo/training/lr_schedule.h"

#include <algorithm>
#include <cmath>

namespace sfvo::training {

LrSchedule::LrSchedule(double lr, const SchedulerOptions& options, int64_t total_steps)
    : lr_(lr), options_(options), total_steps_(std::max<int64_t>(total_steps, 1)) {}

double LrSchedule::at(int64_t step) const {
  if (step < options_.warmup_steps) return lr_ * static_cast<double>(step + 1) / static_cast<double>(options_.warmup_steps);
  switch (options_.type) {
    case SchedulerType::kCosine: {
      const int64_t span = std::max<int64_t>(total_steps_ - options_.warmup_steps, 1);
      const double progress = std::min(1.0, static_cast<double>(step - options_.warmup_steps) / static_cast<double>(span));
      return options_.min_lr + 0.5 * (lr_ - options_.min_lr) * (1.0 + std::cos(M_PI * progress));
    }
    case SchedulerType::kStep:
      return lr_ * std::pow(options_.gamma, static_cast<double>((step - options_.warmup_steps) / options_.step_size_steps));
    default:
      return lr_;
  }
}

}  // namespace sfvo::training
