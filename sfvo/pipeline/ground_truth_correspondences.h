#pragma once

#include <optional>

#include "sfvo/pipeline/correspondence_source.h"

namespace sfvo::pipeline {

struct GroundTruthCorrespondencesOptions {
  /// Pixels with a smaller disparity are left out (their depth is too uncertain). Pixels.
  double min_disparity = 0.5;
  /// Correspondences kept per direction, evenly spaced over the valid pixels (0: all).
  int64_t max_points = 6000;
  /// Throws std::invalid_argument naming the field that violates its rule.
  void validate() const;
};

/// The oracle: correspondences from the dataset's dense ground truth (the disparity of frames t
/// and t+1, the forward flow of t and the backward flow of t+1, as sfvo_synth writes them), at the
/// sequence's resolution with every confidence 1. It isolates the solver and the data path.
class GroundTruthCorrespondences : public CorrespondenceSource {
 public:
  explicit GroundTruthCorrespondences(const GroundTruthCorrespondencesOptions& options = {});
  std::string name() const override { return "gt"; }
  /// Throws InputError naming the sequence and frame when a ground-truth field is missing.
  FramePair pair(const dataset::StereoSequence& sequence, size_t i, StageTimings& timings) override;

 private:
  struct Frame {
    size_t index = 0;
    torch::Tensor disparity;  // [1, H, W], 0 where the ground truth is invalid
    torch::Tensor flow_fw;    // [1, 2, H, W], NaN where invalid (or undefined for the last frame)
    torch::Tensor flow_bw;    // [1, 2, H, W], NaN where invalid (or undefined for the first frame)
    cv::Mat image;
  };
  Frame load(const dataset::StereoSequence& sequence, size_t i) const;

  GroundTruthCorrespondencesOptions options_;
  std::optional<Frame> cached_;
};

}  // namespace sfvo::pipeline
