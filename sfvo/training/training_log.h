#pragma once

#include <cstdint>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

namespace sfvo::training {

/// One training iteration as logged (one JSON line in train_log.jsonl).
struct StepRecord {
  int64_t iteration = 0;  ///< batches consumed since the start of the run (0-based)
  int64_t step = 0;       ///< optimizer steps taken after this iteration
  int64_t epoch = 0;
  double total = 0.0;     ///< the loss (mean over ranks); NaN/inf for a skipped step
  std::vector<std::pair<std::string, double>> terms;
  double lr = 0.0;
  double grad_norm = 0.0;  ///< before clipping; 0 for a skipped step
  double samples_per_s = 0.0;
  bool skipped = false;
  std::string skip_reason;  ///< "non-finite loss" | "non-finite gradient" | "fp16 overflow"
};

/// Appends JSON lines to "<dir>/train_log.jsonl":
///   {"type":"train","iteration":..,"step":..,"epoch":..,"total":..,"terms":{"name":..},"lr":..,
///    "grad_norm":..,"samples_per_s":..,"skipped":false}
///   {"type":"validation","epoch":..,"step":..,"metrics":{"ate_m":..}}
/// Non-finite numbers are written as null (JSON has no NaN).
class TrainingLog {
 public:
  /// Starts a new log (keep_lines < 0), or resumes one: keeps its first `keep_lines` lines (those
  /// written before the checkpoint) and drops the rest, so a resumed run's log reads as if it had
  /// never stopped. Throws InputError naming the path when it cannot be read or written.
  TrainingLog(const std::string& path, int64_t keep_lines);
  void write(const StepRecord& record);
  void write_validation(int64_t epoch, int64_t step, const std::vector<std::pair<std::string, double>>& metrics);
  /// Every train record of the run so far (kept for the plot).
  const std::vector<StepRecord>& records() const { return records_; }
  const std::string& path() const { return path_; }
  /// Lines in the file (saved in checkpoints as meta/log_lines).
  int64_t lines() const { return lines_; }

 private:
  std::string path_;
  std::ofstream out_;
  std::vector<StepRecord> records_;
  int64_t lines_ = 0;
};

/// Parses one train line of the log; throws InputError naming `source` for a malformed line.
StepRecord parse_step_record(const std::string& line, const std::string& source);

/// Draws the loss curves as a PNG: total and every term against the optimizer step, log-scale y,
/// a moving average over noisy curves, skipped steps marked at the bottom, and a legend.
/// Throws InputError naming the path when it cannot be written.
void write_loss_plot(const std::string& path, const std::vector<StepRecord>& records, const std::string& title = "");

}  // namespace sfvo::training
