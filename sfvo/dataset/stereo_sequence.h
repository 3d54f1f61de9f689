#pragma once

#include "sfvo/dataset/gt_codecs.h"
#include "sfvo/geometry/stereo_camera.h"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace sfvo::dataset {

/// One rectified stereo frame: 8-bit images (CV_8UC1 gray or CV_8UC3 BGR) of the sequence's size.
struct StereoFrame {
  cv::Mat left;
  cv::Mat right;
  int64_t timestamp_ns = 0;
};

/// Dense ground truth of the left image of a frame, where the dataset has it (synthetic sequences).
/// Each field is absent when the dataset has no such file for this frame (e.g. no forward flow for
/// the last frame).
struct DenseGroundTruth {
  std::optional<DenseField> disparity;  // CV_32FC1, pixels
  std::optional<DenseField> flow_fw;    // CV_32FC2, to frame i + 1
  std::optional<DenseField> flow_bw;    // CV_32FC2, to frame i − 1
  std::optional<DenseField> depth;      // CV_32FC1, metres

  /// Bits that select fields to read (reading a flow PNG costs as much as reading an image).
  enum Field : unsigned { kDisparity = 1, kFlowForward = 2, kFlowBackward = 4, kDepth = 8, kAll = 15 };
};

/// A rectified stereo sequence that can be read frame by frame: the common interface of KITTI,
/// EuRoC and custom rigs. Frames: T_w_c(i) maps points of the rectified left camera at frame i into
/// the dataset's world. Implementations are safe to read from several threads at once.
class StereoSequence {
 public:
  virtual ~StereoSequence() = default;

  /// A name for logs and sample ids, e.g. "kitti/00" or "euroc/MH_01_easy".
  virtual std::string name() const = 0;
  virtual size_t size() const = 0;
  /// Rectified images and timestamp of frame i. Throws InputError naming the image file when it is
  /// missing, unreadable, or of another size than the sequence's.
  virtual StereoFrame frame(size_t i) const = 0;
  /// Rectified intrinsics and baseline at the sequence's image size.
  virtual StereoCamera camera() const = 0;
  virtual cv::Size image_size() const = 0;
  virtual int64_t timestamp_ns(size_t i) const = 0;
  /// Whether frame i has a ground-truth pose (false outside ground-truth coverage).
  virtual bool has_ground_truth(size_t i) const = 0;
  /// Ground-truth pose of the rectified left camera; throws std::out_of_range without one.
  virtual Eigen::Isometry3d T_w_c(size_t i) const = 0;
  /// Dense ground truth of frame i's left image: the fields selected by `fields` (DenseGroundTruth::Field
  /// bits) that the dataset has (all empty for datasets without it).
  virtual DenseGroundTruth dense_ground_truth(size_t i, unsigned fields = DenseGroundTruth::kAll) const { return {}; }
  /// The dataset's own files and folders that the sequence is read from: calibration, timestamps,
  /// image lists, ground truth and the image folders. What no output of a run may overwrite (frame
  /// overlays are PNGs named by frame index, as KITTI's images are).
  virtual std::vector<std::string> source_paths() const { return {}; }
};

}  // namespace sfvo::dataset
