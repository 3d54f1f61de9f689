#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "sfvo/training/training_log.h"

namespace sfvo::experiment {

/// Watches the confidence reference terms of a training run (conf/<fwd|bwd>/ref_<t|r>, the mean of
/// ReLU(margin - w)) for the collapse seen in session 14's CPU rerun: a term at its maximum, the
/// margin, means every weight of that kind is near 0. The solver does not care about the weights'
/// scale, so training goes on and looks normal, but the head's sigmoid is saturated and in this
/// project's runs the weights stayed there; sfvo_infer then keeps the previous motion on frames
/// whose weight mass falls under its threshold.
class ConfidenceCollapseWatch {
 public:
  /// `margin`: loss.reference_margin (0 disables the reference terms, and the watch). A term counts
  /// as collapsed at or above margin·(1 - 1e-3) for `patience_steps` records in a row.
  explicit ConfidenceCollapseWatch(double margin, int64_t patience_steps = 50);

  /// The warnings this record starts, one per term the first time it has been collapsed for the
  /// patience; skipped records (non-finite) neither count nor reset.
  std::vector<std::string> observe(const training::StepRecord& record);

 private:
  double threshold_;
  int64_t patience_;
  struct Run {
    int64_t length = 0;
    int64_t since_step = 0;
    bool warned = false;
  };
  std::map<std::string, Run> runs_;
};

}  // namespace sfvo::experiment
