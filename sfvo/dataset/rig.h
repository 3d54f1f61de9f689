#pragma once

#include "sfvo/dataset/ground_truth.h"
#include "sfvo/dataset/image_io.h"
#include "sfvo/dataset/rectification.h"
#include "sfvo/dataset/stereo_sequence.h"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace sfvo::dataset {

/// A custom stereo rig described by a JSON file (docs/datasets.md has the format and an example):
/// either "rectified" intrinsics and baseline, or "raw" intrinsics, radial-tangential distortion and
/// the left-to-right extrinsics, which are rectified as for EuRoC; left and right images as folders
/// (with a timestamps file or nanosecond file names) or as lists "timestamp_s path"; optional ground
/// truth in TUM format (pose of the left camera, interpolated to the image times).
/// Frames: T_w_c(i) is the rectified left camera. Paths are relative to `root` when it is given,
/// else to the rig file's folder.
class RigSequence : public StereoSequence {
 public:
  /// Throws InputError naming the rig file and JSON key (or the listed file and line) for bad input.
  RigSequence(const std::string& rig_path, const std::string& root = "", const std::string& name = "");

  std::string name() const override { return "rig/" + name_; }
  size_t size() const override { return left_.size(); }
  StereoFrame frame(size_t i) const override;
  StereoCamera camera() const override { return camera_; }
  cv::Size image_size() const override { return size_; }
  int64_t timestamp_ns(size_t i) const override { return timestamps_ns_.at(i); }
  bool has_ground_truth(size_t i) const override { return i < T_w_c_.size() && T_w_c_[i].has_value(); }
  Eigen::Isometry3d T_w_c(size_t i) const override;
  std::vector<std::string> source_paths() const override { return source_paths_; }

 private:
  std::string name_;
  StereoCamera camera_;
  cv::Size size_;
  ColorMode mode_ = ColorMode::kGray;
  std::unique_ptr<StereoRectifier> rectifier_;  // null for a rectified rig
  std::vector<std::string> left_, right_;
  std::vector<int64_t> timestamps_ns_;
  std::vector<std::optional<Eigen::Isometry3d>> T_w_c_;
  std::vector<std::string> source_paths_;
};

}  // namespace sfvo::dataset
