#pragma once

#include <torch/torch.h>

#include <functional>

#include "sfvo/geometry/dense_correspondences.h"
#include "sfvo/model/confidence_head.h"
#include "sfvo/model/unimatch/unimatch.h"
#include "sfvo/solver/pnp.h"

namespace sfvo::model {

/// Hyper-parameters of the SFVO network (paper §III). The solver's options are the experiment's
/// `solver` section; everything else is here (config section `model`).
struct SfvoNetworkOptions {
  /// The stereo and flow UniMatch models (scale 1, 1/8 outputs; the upsampler is not built).
  unimatch::UniMatchOptions stereo = [] {
    unimatch::UniMatchOptions o;
    o.task = unimatch::Task::kStereo;
    o.with_upsampler = false;
    return o;
  }();
  unimatch::UniMatchOptions flow = [] {
    unimatch::UniMatchOptions o;
    o.task = unimatch::Task::kFlow;
    o.with_upsampler = false;
    return o;
  }();
  /// One UniMatch (the flow model's weights and options) for both tasks, as the unified model.
  bool share_unimatch = false;
  ConfidenceHeadOptions confidence;
  /// Pixels whose 1/8-resolution disparity is below this carry no depth (too far or unmatched).
  double min_disparity = 0.1;

  /// Throws std::invalid_argument naming every field that violates its rule.
  void validate() const;
  /// Image width and height must be multiples of this.
  int64_t size_divisor() const;
};

/// Two rectified stereo frames and their camera. Images [B, 3, H, W] float RGB in [0, 255] (H, W
/// multiples of SfvoNetworkOptions::size_divisor()); intrinsics [B, 4] (fx, fy, cx, cy) in pixels of
/// the images; baseline_m [B]. R_init [B, 3, 3], t_init [B, 3] warm-start the solver (the previous
/// frame's motion at test time; identity when undefined).
struct SfvoInputs {
  torch::Tensor left_t, right_t, left_t1, right_t1;
  torch::Tensor intrinsics;
  torch::Tensor baseline_m;
  torch::Tensor R_init, t_init;
  /// Optional: the flow model's CNN features of left_t, as the previous pair's
  /// SfvoOutput::flow_features_t1 returned them; the flow pass then runs its backbone on left_t1
  /// alone. [B, C, h, w].
  torch::Tensor flow_features_t;
  /// Optional: left_t1's, from flow_features(left_t1) (a runner that computes them with each
  /// frame's stereo); with both given the flow pass runs no backbone. [B, C, h, w].
  torch::Tensor flow_features_t1;
  /// Run the solver (training); false leaves SfvoOutput::pose empty for callers that solve
  /// themselves (the odometry, warm-started frame to frame).
  bool solve = true;
};

/// UniMatch stereo of one frame: the left view's disparity and its stereo transformer features.
/// A sequence runner computes it once per frame and reuses frame t+1's for the next pair.
/// Shapes: disparity [B, 1, h, w] (1/8 pixels), features [B, C, h, w].
struct StereoMatch {
  torch::Tensor disparity;
  torch::Tensor features;
  torch::Tensor matching;  ///< the disparity before propagation (optional: SfvoOutput's *_matching)
};

/// Everything one forward pass computes, at the 1/8 resolution (h, w) = (H/8, W/8).
struct SfvoOutput {
  torch::Tensor disparity_t, disparity_t1;  ///< [B, 1, h, w], 1/8 pixels (left view)
  torch::Tensor flow_forward;               ///< [B, 2, h, w], 1/8 pixels, left t -> left t+1
  torch::Tensor flow_backward;              ///< [B, 2, h, w], left t+1 -> left t
  /// The same four fields before UniMatch's self-attention propagation: its global-matching
  /// output, which the propagation only averages (and whose gradient it cuts, as upstream does),
  /// so that only a loss on these trains the matching itself.
  torch::Tensor disparity_t_matching, disparity_t1_matching, flow_forward_matching, flow_backward_matching;
  torch::Tensor intrinsics;                 ///< [B, 4] at 1/8
  DenseCorrespondences correspondences;     ///< [B, h*w, ...] both directions (dense_correspondences.h)
  ConfidenceMaps confidence;                ///< [B, 1, h, w] each
  PnpSolution pose;                         ///< T_t1_t: X_{t+1} = R X_t + t (empty unless inputs.solve)
  torch::Tensor flow_features_t1;           ///< [B, C, h, w] flow CNN features of left t+1 (next pair's flow_features_t)
};

/// The bidirectional PnP problem of a forward pass: its dense correspondences weighted by its
/// confidence maps (translation weights absent for a coupled head).
PnpProblem pnp_problem(const SfvoOutput& out);

/// The SFVO network (paper Fig. 2): UniMatch stereo on frames t and t+1 and bidirectional flow
/// between the left images, at 1/8 and without upsampling; depth Z = fx·b/δ; dense forward and
/// backward 3D-2D correspondences; the confidence head's four maps; the bidirectional PnP.
/// End-to-end differentiable. Keys: stereo.* (absent when shared), flow.*, confidence.*.
class SfvoNetworkImpl : public torch::nn::Module {
 public:
  SfvoNetworkImpl(const SfvoNetworkOptions& options, const PnpOptions& solver);

  /// Throws c10::Error naming the input on a shape, dtype or device mismatch.
  SfvoOutput forward(const SfvoInputs& inputs);

  /// Stereo of one frame. Shapes: left, right [B, 3, H, W] in [0, 255].
  StereoMatch match_stereo(const torch::Tensor& left, const torch::Tensor& right);

  /// The flow model's CNN features of one left image, as SfvoInputs::flow_features_t takes them
  /// (for the first pair of a sequence; later pairs return them). Shapes: [B, 3, H, W] in
  /// [0, 255] -> [B, C, H/8, W/8].
  torch::Tensor flow_features(const torch::Tensor& left);

  /// forward() with both frames' stereo given (frame by frame over a sequence each frame's
  /// stereo runs once, not twice); inputs.right_t and right_t1 are not used and may be undefined.
  /// Same result as forward() for the match_stereo() of the same images.
  SfvoOutput forward_with_stereo(const SfvoInputs& inputs, const StereoMatch& stereo_t, const StereoMatch& stereo_t1);

  /// Called with the name of each stage as it ends — "stereo" (match_stereo), then in
  /// forward_with_stereo "flow", "geometry" (depth and correspondences), "confidence", "pnp" — when
  /// set: the end-to-end benchmark's per-stage clock. Unset (the default) it costs nothing.
  void set_stage_listener(std::function<void(const char* stage)> listener) { stage_listener_ = std::move(listener); }

  const SfvoNetworkOptions& options() const { return options_; }
  unimatch::UniMatch& stereo_model() { return options_.share_unimatch ? flow : stereo; }
  unimatch::UniMatch& flow_model() { return flow; }
  PnpSolver& solver() { return solver_; }
  /// Parameter-name prefixes of the UniMatch models and of the confidence head (freezing).
  std::vector<std::string> unimatch_prefixes() const;
  std::vector<std::string> head_prefixes() const { return {"confidence."}; }

 private:
  SfvoNetworkOptions options_;
  unimatch::UniMatch stereo{nullptr}, flow{nullptr};
  ConfidenceHead confidence{nullptr};
  PnpSolver solver_{nullptr};
  std::function<void(const char*)> stage_listener_;
  void stage_done(const char* stage) const {
    if (stage_listener_) stage_listener_(stage);
  }
};
TORCH_MODULE(SfvoNetwork);

/// The intrinsics of the 1/8 grid: pixel centres stay pixel centres, c' = (c + 0.5)/8 − 0.5.
/// Shapes: [B, 4] -> [B, 4].
torch::Tensor eighth_intrinsics(const torch::Tensor& intrinsics, int64_t factor = 8);

}  // namespace sfvo::model
