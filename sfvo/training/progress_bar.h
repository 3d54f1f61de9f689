#pragma once

#include <cstdint>
#include <string>

namespace sfvo::training {

/// A one-line progress bar on stderr, redrawn in place:
///   epoch 2/10 [#########-----------]  340/1000  34%  12.3 samples/s  ETA 00:01:23  loss 0.123 photo 0.1
class ProgressBar {
 public:
  /// `enabled` false draws nothing (not a terminal, or progress = "never").
  explicit ProgressBar(bool enabled) : enabled_(enabled) {}
  /// Redraws with `done` of `total` iterations of the run, `eta_s` seconds left and a status text.
  void update(int64_t epoch, int64_t epochs, int64_t done_in_epoch, int64_t epoch_total, double samples_per_s,
              double eta_s, const std::string& status);
  /// Ends the line (before other output, and at the end).
  void finish();

 private:
  bool enabled_;
  bool drawn_ = false;
};

/// "hh:mm:ss" of a duration in seconds ("--:--:--" when not finite).
std::string format_duration(double seconds);

}  // namespace sfvo::training
