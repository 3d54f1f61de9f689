#include "sfvo/model/sfvo_network.h"

#include <sstream>
#include <stdexcept>

#include "sfvo/core/number_text.h"
#include "sfvo/core/torch_compat.h"
#include "sfvo/geometry/projection.h"

namespace sfvo::model {

void SfvoNetworkOptions::validate() const {
  std::ostringstream problems;
  auto add = [&](const std::string& problem) {
    if (problems.tellp() > 0) problems << "; ";
    problems << problem;
  };
  auto check = [&](const char* prefix, const unimatch::UniMatchOptions& o, unimatch::Task task) {
    try {
      o.validate(std::string(prefix) + ".");
    } catch (const std::exception& e) {
      add(e.what());
    }
    if (o.task != task) add(std::string(prefix) + ".task = " + unimatch::to_string(o.task) + " violates == " + unimatch::to_string(task));
  };
  if (!share_unimatch) check("model.stereo", stereo, unimatch::Task::kStereo);
  check("model.flow", flow, unimatch::Task::kFlow);
  try {
    confidence.validate();
  } catch (const std::exception& e) {
    add(std::string("model.") + e.what());
  }
  if (!(min_disparity > 0) || !std::isfinite(min_disparity))
    add("model.min_disparity = " + number_text(min_disparity) + " violates > 0 and finite");
  if (problems.tellp() > 0) throw std::invalid_argument(problems.str());
}

int64_t SfvoNetworkOptions::size_divisor() const {
  return share_unimatch ? flow.size_divisor() : std::max(stereo.size_divisor(), flow.size_divisor());
}

torch::Tensor eighth_intrinsics(const torch::Tensor& intrinsics, int64_t factor) {
  const double s = 1.0 / static_cast<double>(factor);
  const auto focal = intrinsics.narrow(1, 0, 2) * s;                 // [B, 2]
  const auto centre = (intrinsics.narrow(1, 2, 2) + 0.5) * s - 0.5;  // [B, 2]
  return torch::cat({focal, centre}, 1);
}

SfvoNetworkImpl::SfvoNetworkImpl(const SfvoNetworkOptions& options, const PnpOptions& solver) : options_(options) {
  options_.validate();
  if (!options_.share_unimatch) stereo = register_module("stereo", unimatch::UniMatch(options_.stereo));
  flow = register_module("flow", unimatch::UniMatch(options_.flow));
  const int64_t stereo_channels =
      options_.share_unimatch ? options_.flow.feature_channels : options_.stereo.feature_channels;
  const int64_t maps = solver.mode == PnpMode::kDecoupled ? 2 : 1;
  confidence = register_module(
      "confidence", ConfidenceHead(options_.confidence, stereo_channels, options_.flow.feature_channels, maps));
  solver_ = register_module("solver", PnpSolver(solver));
}

std::vector<std::string> SfvoNetworkImpl::unimatch_prefixes() const {
  if (options_.share_unimatch) return {"flow."};
  return {"stereo.", "flow."};
}

namespace {

// `with_right`: forward() needs the right images; forward_with_stereo() has their stereo already.
void check_inputs(const SfvoInputs& in, int64_t divisor, bool with_right) {
  const auto& ref = in.left_t;
  TORCH_CHECK(ref.defined() && ref.dim() == 4 && ref.size(1) == 3, "SfvoNetwork: expected left_t [B, 3, H, W], got ",
              ref.defined() ? ref.sizes() : c10::IntArrayRef{});
  TORCH_CHECK(ref.is_floating_point(), "SfvoNetwork: expected floating-point images, got ", ref.scalar_type());
  for (const auto& [name, t] : {std::pair{"right_t", in.right_t}, std::pair{"left_t1", in.left_t1},
                                std::pair{"right_t1", in.right_t1}}) {
    if (!with_right && std::string(name).rfind("right", 0) == 0) continue;
    TORCH_CHECK(t.defined() && t.sizes() == ref.sizes() && t.scalar_type() == ref.scalar_type() &&
                    t.device() == ref.device(),
                "SfvoNetwork: expected ", name, " like left_t ", ref.sizes(), " ", ref.scalar_type(), " on ",
                ref.device(), ", got ", t.defined() ? t.sizes() : c10::IntArrayRef{});
  }
  TORCH_CHECK(ref.size(2) % divisor == 0 && ref.size(3) % divisor == 0, "SfvoNetwork: expected H and W multiples of ",
              divisor, ", got ", ref.size(2), "x", ref.size(3));
  const int64_t b = ref.size(0);
  TORCH_CHECK(in.intrinsics.defined() && in.intrinsics.dim() == 2 && in.intrinsics.size(0) == b &&
                  in.intrinsics.size(1) == 4 && in.intrinsics.device() == ref.device(),
              "SfvoNetwork: expected intrinsics [", b, ", 4] on ", ref.device(), ", got ",
              in.intrinsics.defined() ? in.intrinsics.sizes() : c10::IntArrayRef{});
  TORCH_CHECK(in.baseline_m.defined() && in.baseline_m.dim() == 1 && in.baseline_m.size(0) == b &&
                  in.baseline_m.device() == ref.device(),
              "SfvoNetwork: expected baseline_m [", b, "] on ", ref.device(), ", got ",
              in.baseline_m.defined() ? in.baseline_m.sizes() : c10::IntArrayRef{});
}

// The log depth of valid pixels (0 elsewhere) and the validity as a float map, for the head.
std::pair<torch::Tensor, torch::Tensor> depth_fields(const DenseDirection& d, int64_t b, int64_t h, int64_t w) {
  const auto z = d.points.select(2, 2).view({b, 1, h, w});  // [B, 1, h, w]
  const auto valid = d.valid.view({b, 1, h, w});
  const auto log_depth = torch::where(valid, torch::log(z.clamp_min(1e-6)), torch::zeros_like(z));
  return {log_depth, valid.to(z.scalar_type())};
}

}  // namespace

PnpProblem pnp_problem(const SfvoOutput& out) {
  auto direction = [](const DenseDirection& d, const torch::Tensor& w_rotation, const torch::Tensor& w_translation) {
    return Correspondences::weighted_by_maps(d.points, d.bearings, d.valid, w_rotation, w_translation);
  };
  PnpProblem problem;
  problem.forward = direction(out.correspondences.forward, out.confidence.rotation_forward,
                              out.confidence.translation_forward);
  problem.backward = direction(out.correspondences.backward, out.confidence.rotation_backward,
                               out.confidence.translation_backward);
  return problem;
}

StereoMatch SfvoNetworkImpl::match_stereo(const torch::Tensor& left, const torch::Tensor& right) {
  TORCH_CHECK(left.defined() && right.defined() && left.dim() == 4 && left.sizes() == right.sizes(),
              "SfvoNetwork::match_stereo: expected left and right [B, 3, H, W] of one shape, got ",
              left.defined() ? left.sizes() : c10::IntArrayRef{}, " and ", right.defined() ? right.sizes() : c10::IntArrayRef{});
  unimatch::MatchRequest request;
  request.full_resolution = false;
  request.task = unimatch::Task::kStereo;
  const auto out = stereo_model()->forward(unimatch::normalize_imagenet(left), unimatch::normalize_imagenet(right), request);
  stage_done("stereo");
  return {out.propagated, out.feature0, out.matching};
}

torch::Tensor SfvoNetworkImpl::flow_features(const torch::Tensor& left) {
  return flow->backbone_features(left, unimatch::Task::kFlow);
}

SfvoOutput SfvoNetworkImpl::forward(const SfvoInputs& in) {
  check_inputs(in, options_.size_divisor(), /*with_right=*/true);
  const int64_t b = in.left_t.size(0);
  // Stereo on both frames in one batch: [t; t+1].
  const auto both = match_stereo(torch::cat({in.left_t, in.left_t1}, 0), torch::cat({in.right_t, in.right_t1}, 0));
  return forward_with_stereo(
      in, {both.disparity.narrow(0, 0, b), both.features.narrow(0, 0, b), both.matching.narrow(0, 0, b)},
      {both.disparity.narrow(0, b, b), both.features.narrow(0, b, b), both.matching.narrow(0, b, b)});
}

SfvoOutput SfvoNetworkImpl::forward_with_stereo(const SfvoInputs& in, const StereoMatch& stereo_t,
                                                const StereoMatch& stereo_t1) {
  check_inputs(in, options_.size_divisor(), /*with_right=*/false);
  const int64_t b = in.left_t.size(0);
  const int64_t h8 = in.left_t.size(2) / options_.flow.upsample_factor, w8 = in.left_t.size(3) / options_.flow.upsample_factor;
  for (const auto& [name, s] : {std::pair{"stereo_t", &stereo_t}, std::pair{"stereo_t1", &stereo_t1}}) {
    TORCH_CHECK(s->disparity.defined() && s->disparity.dim() == 4 && s->disparity.size(0) == b &&
                    s->disparity.size(1) == 1 && s->disparity.size(2) == h8 && s->disparity.size(3) == w8 &&
                    s->features.defined() && s->features.dim() == 4 && s->features.size(0) == b &&
                    s->features.size(2) == h8 && s->features.size(3) == w8,
                "SfvoNetwork: expected ", name, " disparity [", b, ", 1, ", h8, ", ", w8, "] and features [", b, ", C, ",
                h8, ", ", w8, "], got ", s->disparity.defined() ? s->disparity.sizes() : c10::IntArrayRef{}, " and ",
                s->features.defined() ? s->features.sizes() : c10::IntArrayRef{});
  }
  const auto options = in.left_t.options();
  const auto intrinsics = in.intrinsics.to(options.dtype());
  const auto baseline = in.baseline_m.to(options.dtype());

  // Forward and backward flow in one pass: [fw; bw].
  unimatch::MatchRequest flow_request;
  flow_request.full_resolution = false;
  flow_request.bidirectional = true;
  flow_request.task = unimatch::Task::kFlow;
  flow_request.image0_features = in.flow_features_t;
  flow_request.image1_features = in.flow_features_t1;
  const auto flow_out = flow->forward(in.left_t, in.left_t1, flow_request);
  stage_done("flow");

  const auto fp32 = [&](const torch::Tensor& t) { return t.to(options.dtype()); };
  SfvoOutput out;
  out.flow_features_t1 = flow_out.backbone_features.narrow(0, b, b);
  FrameEvidence frame_t, frame_t1;
  {
    // Geometry and solver in float32 even under mixed precision: depth from small disparities,
    // bearings and the Wahba SVD lose too much in 16 bits (and CUDA has no half-precision SVD).
    compat::CudaAutocastPause full_precision;
    out.disparity_t = fp32(stereo_t.disparity);    // [B, 1, h, w]
    out.disparity_t1 = fp32(stereo_t1.disparity);  // [B, 1, h, w]
    out.flow_forward = fp32(flow_out.propagated.narrow(0, 0, b));    // [B, 2, h, w]
    out.flow_backward = fp32(flow_out.propagated.narrow(0, b, b));   // [B, 2, h, w]
    out.flow_forward_matching = fp32(flow_out.matching.narrow(0, 0, b));
    out.flow_backward_matching = fp32(flow_out.matching.narrow(0, b, b));
    if (stereo_t.matching.defined()) out.disparity_t_matching = fp32(stereo_t.matching);
    if (stereo_t1.matching.defined()) out.disparity_t1_matching = fp32(stereo_t1.matching);
    out.intrinsics = eighth_intrinsics(intrinsics, options_.flow.upsample_factor);
    out.correspondences = dense_correspondences(out.disparity_t, out.disparity_t1, out.flow_forward, out.flow_backward,
                                                out.intrinsics, baseline, options_.min_disparity);
    const int64_t h = out.disparity_t.size(2), w = out.disparity_t.size(3);
    frame_t.stereo_features = fp32(stereo_t.features);
    frame_t1.stereo_features = fp32(stereo_t1.features);
    frame_t.flow_features = fp32(flow_out.feature0);
    frame_t1.flow_features = fp32(flow_out.feature1);
    frame_t.flow = out.flow_forward;
    frame_t1.flow = out.flow_backward;
    frame_t.disparity = out.disparity_t;
    frame_t1.disparity = out.disparity_t1;
    std::tie(frame_t.log_depth, frame_t.valid) = depth_fields(out.correspondences.forward, b, h, w);
    std::tie(frame_t1.log_depth, frame_t1.valid) = depth_fields(out.correspondences.backward, b, h, w);
    stage_done("geometry");
  }
  // The head's transformer runs under the caller's autocast: its output is a weight, and in
  // float32 its global attention over h*w tokens misses the fused half-precision kernels (it was a
  // third of a 480x640 frame on an H200). The head keeps its depth prior and sigmoid in float32.
  out.confidence = confidence->forward(frame_t, frame_t1);
  stage_done("confidence");

  compat::CudaAutocastPause full_precision;
  if (!in.solve) return out;
  const auto problem = pnp_problem(out);
  out.pose = solver_->forward(problem, in.R_init, in.t_init);
  stage_done("pnp");
  return out;
}

}  // namespace sfvo::model
