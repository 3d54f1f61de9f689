#pragma once

#include "sfvo/dataset/stereo_sequence.h"
#include "sfvo/geometry/stereo_camera.h"

#include <Eigen/Geometry>
#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace sfvo::dataset {

/// How training samples are made from sequences.
struct SampleOptions {
  /// The pair is (t, t + stride).
  int stride = 1;
  /// Output size; 0 keeps the sequence's size rounded down to a multiple of `factor`.
  int width = 0;
  int height = 0;
  /// The model's size factor (UniMatch at 1/8 with a further /4 stage: 32); width and height must be
  /// multiples of it.
  int factor = 32;
  /// "resize" scales the images to the size, "center_crop" and "random_crop" cut it out (the crop
  /// window is the same for all four images, so stereo and temporal geometry stay exact).
  std::string resize_mode = "resize";
  /// Photometric augmentation: brightness ×[1 − b, 1 + b], contrast ×[1 − c, 1 + c] about the mean,
  /// gamma in [1 − g, 1 + g]; `augment_per_image` draws them for each of the four images.
  bool augment = false;
  double brightness = 0.2;
  double contrast = 0.2;
  double gamma = 0.15;
  bool augment_per_image = false;
  /// Skip pairs without a ground-truth pose for both frames (training); false keeps them (inference).
  bool require_pose = true;
  /// Read dense ground truth (disparity, flow, depth) when the dataset has it.
  bool load_dense_ground_truth = true;

  /// Throws std::invalid_argument naming each field that violates its rule, as
  /// "<key_prefix><field> = <value> violates <rule>" (the config reads these as data.samples.*).
  void validate(const std::string& key_prefix = "data.samples.") const;
};

/// One training sample: two rectified stereo frames at t and t + stride.
/// Shapes: images [3, H, W] float32 RGB 0..255; disparity/depth [1, H, W]; flows [2, H, W] (u, v
/// pixels); valid masks [1, H, W] bool. Frames: T_next_cur maps left-camera points at t into the
/// left camera at t + stride (X_next = R X_cur + t); units metres.
struct StereoPairSample {
  torch::Tensor left, right, left_next, right_next;
  StereoCamera camera;  // at the sample resolution
  bool has_pose = false;
  Eigen::Isometry3d T_next_cur = Eigen::Isometry3d::Identity();
  torch::Tensor T_next_cur_tensor;  // [4, 4] float64
  int64_t timestamp_ns = 0;
  int64_t timestamp_next_ns = 0;
  std::string sequence;
  size_t index = 0;  // frame index of t in its sequence
  // Dense ground truth of the left image at t (undefined tensors when the dataset has none).
  torch::Tensor disparity, disparity_valid;
  torch::Tensor depth, depth_valid;
  torch::Tensor flow_fw, flow_fw_valid;  // t -> t + 1 (stride 1 only)
  torch::Tensor flow_bw, flow_bw_valid;  // t + 1 -> t, on the left image at t + 1 (stride 1 only)
};

/// Samples stacked along a batch dimension B. Dense ground truth is stacked when every sample has
/// it and left undefined otherwise.
struct StereoPairBatch {
  torch::Tensor left, right, left_next, right_next;  // [B, 3, H, W]
  torch::Tensor intrinsics;                          // [B, 4] fx, fy, cx, cy (float32)
  torch::Tensor baseline_m;                          // [B] float32
  torch::Tensor T_next_cur;                          // [B, 4, 4] float64
  torch::Tensor pose_valid;                          // [B] bool
  torch::Tensor disparity, disparity_valid, depth, depth_valid;    // [B, 1, H, W]
  torch::Tensor flow_fw, flow_fw_valid, flow_bw, flow_bw_valid;    // [B, 2 | 1, H, W]
  std::vector<std::string> sequences;
  std::vector<size_t> indices;
  std::vector<int64_t> timestamps_ns;
  int64_t size() const { return left.defined() ? left.size(0) : 0; }
};

/// Stacks samples of one size into a batch. Throws std::invalid_argument for an empty list or
/// samples of different sizes.
StereoPairBatch collate(const std::vector<StereoPairSample>& samples);

/// The pairs of a set of sequences, turned into samples on demand (from any thread).
class StereoPairDataset {
 public:
  StereoPairDataset(std::vector<std::shared_ptr<const StereoSequence>> sequences, SampleOptions options);

  size_t size() const { return pairs_.size(); }
  /// Sample k; `seed` drives the crop and augmentation, so a sample is a pure function of (k, seed).
  StereoPairSample get(size_t k, uint64_t seed) const;
  const SampleOptions& options() const { return options_; }

 private:
  struct Pair {
    size_t sequence;
    size_t frame;
  };
  std::vector<std::shared_ptr<const StereoSequence>> sequences_;
  SampleOptions options_;
  std::vector<Pair> pairs_;
};

}  // namespace sfvo::dataset
