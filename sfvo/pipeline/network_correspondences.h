#pragma once

#include <torch/torch.h>

#include <memory>
#include <optional>

#include "sfvo/geometry/flow_consistency.h"
#include "sfvo/pipeline/correspondence_source.h"

namespace sfvo::pipeline {

/// What a learned model gives for one frame pair, at its 1/8 grid (batch 1): the fields the
/// correspondences are made of and the confidence maps. Shapes: disparities [1, 1, h, w],
/// flows [1, 2, h, w] in 1/8 pixels; intrinsics [1, 4] at 1/8; maps [1, 1, h, w] (translation maps
/// undefined for a coupled model).
/// A model that solves the pose itself (an exported one) also returns it: R [1, 3, 3], t [1, 3],
/// valid [1] bool; undefined otherwise.
struct NetworkFields {
  torch::Tensor disparity_t, disparity_t1, flow_forward, flow_backward, intrinsics;
  torch::Tensor rotation_forward, translation_forward, rotation_backward, translation_backward;
  torch::Tensor R_next_cur, t_next_cur, pose_valid;
};

/// Network-ready inputs of one frame pair (batch 1, on the model's device): images [1, 3, H, W]
/// float RGB in [0, 255] at the network's size, intrinsics [1, 4] at that size, baseline_m [1],
/// and the warm start of a model that solves (the previous motion; R_init [1, 3, 3], t_init [1, 3]).
struct NetworkInputs {
  torch::Tensor left_t, right_t, left_t1, right_t1, intrinsics, baseline_m;
  torch::Tensor R_init, t_init;
};

/// One frame's stereo result, opaque to the pipeline: kept from frame t+1 of a pair and reused as
/// frame t of the next, so that each frame is stereo-matched once. flow_features, the flow
/// model's CNN features of the left image, where the model computes them with the stereo
/// (undefined for exports that predate it: their pair computes them).
struct StereoState {
  torch::Tensor disparity, features, flow_features;
};

/// A model as the odometry runs it: the in-process SfvoNetwork while training validates
/// (sfvo/experiment), or an exported TorchScript model in sfvo_infer, which links no network code.
class CorrespondenceNetwork {
 public:
  virtual ~CorrespondenceNetwork() = default;
  /// Shapes: left, right [1, 3, H, W] (as NetworkInputs).
  virtual StereoState stereo(const torch::Tensor& left, const torch::Tensor& right) = 0;
  /// The fields of a pair from both frames' stereo; inputs.right_* are not used.
  virtual NetworkFields pair(const NetworkInputs& inputs, const StereoState& t, const StereoState& t1) = 0;
};

struct NetworkCorrespondencesOptions {
  /// The network's input size; 0 rounds the sequence's size down to a multiple of `size_divisor`
  /// (after resizing the other side, when only one is given, to keep the aspect ratio).
  int width = 0;
  int height = 0;
  int size_divisor = 32;
  /// Pixels with less 1/8 disparity carry no depth.
  double min_disparity = 0.1;
  /// Zero both weights of each pixel whose flow fails the forward-backward check (an extension
  /// beyond the paper): a flow off by several pixels in one direction, which the confidence head
  /// need not notice, then leaves no weight behind. A model that solves inside solved on the
  /// unchecked weights, so its solution is dropped whenever the check removed weight, and the
  /// odometry solves instead. The consistent shares are measured either way.
  bool check_flow_consistency = false;
  /// The check's thresholds, in the 1/8 grid's pixels.
  FlowConsistencyOptions flow_consistency;
  torch::Device device = torch::kCPU;
  /// Throws std::invalid_argument naming every field that violates its rule.
  void validate() const;
};

/// Correspondences and confidence from a learned model: frames are resized to the network's size,
/// run through it, and turned into dense 3D-2D correspondences at 1/8 with the model's four maps as
/// the solver's rotation and translation weights (translation_weights defined: the odometry uses them
/// as they are, without its depth split).
class NetworkCorrespondences final : public CorrespondenceSource {
 public:
  NetworkCorrespondences(std::shared_ptr<CorrespondenceNetwork> network, const NetworkCorrespondencesOptions& options);
  std::string name() const override { return "model"; }
  FramePair pair(const dataset::StereoSequence& sequence, size_t i, StageTimings& timings) override;
  void set_warm_start(const Eigen::Isometry3d& T_next_cur) override { warm_start_ = T_next_cur; }

 private:
  std::shared_ptr<CorrespondenceNetwork> network_;
  NetworkCorrespondencesOptions options_;
  size_t cached_index_ = 0;
  StereoState cached_;  ///< stereo of frame cached_index_ (the last pair's t+1)
  torch::Tensor cached_left_;  ///< that frame's left image as the network took it, [1, 3, h, w]
  Eigen::Isometry3d warm_start_ = Eigen::Isometry3d::Identity();
};

/// The network input size for an image of width x height: options' size, or the image's rounded
/// down to a multiple of size_divisor. Throws InputError when that leaves no pixels.
std::pair<int, int> network_input_size(int width, int height, const NetworkCorrespondencesOptions& options);

}  // namespace sfvo::pipeline
