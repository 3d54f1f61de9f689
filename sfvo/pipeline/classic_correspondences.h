#pragma once

#include <opencv2/core.hpp>
#include <opencv2/video/tracking.hpp>
#include <opencv2/calib3d.hpp>

#include <optional>

#include "sfvo/pipeline/correspondence_source.h"

namespace sfvo::pipeline {

struct ClassicCorrespondencesOptions {
  /// Working resolution relative to the sequence's images; 0 picks the largest of 1, 1/2, 1/4 that
  /// keeps the width at most 700 px (the solver and the matchers cost grows with the pixel count).
  double scale = 0.0;
  /// StereoSGBM: disparity search range (a multiple of 16; 0: width/5 rounded up to 16) and block size.
  int num_disparities = 0;
  int block_size = 5;
  /// Pixels with a smaller disparity at the working resolution are left out. Pixels.
  double min_disparity = 1.0;
  /// Confidence = exp(-e_lr²/sigma_lr²) · exp(-e_fb²/sigma_fb²), with e_lr the left-right disparity
  /// disagreement and e_fb the forward-backward flow round-trip error. Pixels (working resolution).
  /// Tuned on sfvo_synth sequences (640x192, 80 frames): going from (1, 1) to (0.5, 0.25) lowered
  /// the ATE from 0.098 m to 0.062 m (docs/inference.md).
  double sigma_lr = 0.5;
  double sigma_fb = 0.25;
  /// Correspondences kept per direction, evenly spaced over the valid pixels (0: all).
  int64_t max_points = 6000;
  /// Throws std::invalid_argument naming every field that violates its rule.
  void validate() const;
};

/// Correspondences without a learned model: OpenCV StereoSGBM disparity (left and right, for the
/// left-right check) and DIS optical flow (preset MEDIUM) forward and backward, with confidences
/// from the left-right and forward-backward consistency errors.
class ClassicCorrespondences : public CorrespondenceSource {
 public:
  explicit ClassicCorrespondences(const ClassicCorrespondencesOptions& options = {});
  std::string name() const override { return "classic"; }
  FramePair pair(const dataset::StereoSequence& sequence, size_t i, StageTimings& timings) override;

 private:
  struct Frame {
    size_t index = 0;
    cv::Mat gray;          // CV_8UC1, working resolution
    cv::Mat image;         // the left image at the working resolution (for overlays)
    cv::Mat disparity;     // CV_32FC1, pixels; 0 where SGBM found none
    cv::Mat lr_weight;     // CV_32FC1 in [0, 1]
  };
  Frame prepare(const dataset::StereoSequence& sequence, size_t i, StageTimings& timings);
  cv::Size working_size(const cv::Size& image_size) const;

  ClassicCorrespondencesOptions options_;
  cv::Ptr<cv::StereoSGBM> sgbm_;
  cv::Ptr<cv::DISOpticalFlow> dis_;
  std::optional<Frame> cached_;
};

}  // namespace sfvo::pipeline
