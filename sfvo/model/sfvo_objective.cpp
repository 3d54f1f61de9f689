#include "sfvo/model/sfvo_objective.h"

#include <sstream>
#include <stdexcept>

#include "sfvo/core/error.h"
#include "sfvo/core/number_text.h"
#include "sfvo/geometry/projection.h"
#include "sfvo/geometry/se3.h"
#include "sfvo/loss/confidence_loss.h"
#include "sfvo/loss/correspondence_loss.h"
#include "sfvo/loss/flow_supervision.h"

namespace F = torch::nn::functional;

namespace sfvo::model {

std::string to_string(Supervision value) { return value == Supervision::kPose ? "pose" : "self"; }

Supervision supervision_from_string(const std::string& name) {
  if (name == "pose") return Supervision::kPose;
  if (name == "self") return Supervision::kSelf;
  throw std::invalid_argument("supervision = \"" + name + "\": expected \"pose\" or \"self\"");
}

void ObjectiveOptions::validate() const {
  std::ostringstream problems;
  auto rule = [&](bool ok, const std::string& problem) {
    if (ok) return;
    if (problems.tellp() > 0) problems << "; ";
    problems << problem;
  };
  rule(photometric_weight >= 0 && std::isfinite(photometric_weight),
       "loss.photometric_weight = " + number_text(photometric_weight) + " violates >= 0 and finite");
  rule(correspondence_supervision_weight >= 0 && std::isfinite(correspondence_supervision_weight),
       "loss.correspondence_supervision_weight = " + number_text(correspondence_supervision_weight) +
           " violates >= 0 and finite");
  rule(correspondence_matching_weight >= 0 && std::isfinite(correspondence_matching_weight),
       "loss.correspondence_matching_weight = " + number_text(correspondence_matching_weight) +
           " violates >= 0 and finite");
  rule(flow_gain_weight >= 0 && std::isfinite(flow_gain_weight),
       "loss.flow_gain_weight = " + number_text(flow_gain_weight) + " violates >= 0 and finite");
  for (const auto& [key, value] : {std::pair{"translation_weight", terms.translation_weight},
                                   std::pair{"rotation_weight", terms.rotation_weight}}) {
    rule(value >= 0 && std::isfinite(value),
         std::string("loss.") + key + " = " + number_text(value) + " violates >= 0 and finite");
  }
  const auto& c = terms.confidence;
  rule(c.reference_margin >= 0 && c.reference_margin < 1,
       "loss.reference_margin = " + number_text(c.reference_margin) + " violates in [0, 1)");
  rule(c.weight_epsilon > 0, "loss.weight_epsilon = " + number_text(c.weight_epsilon) + " violates > 0");
  rule(c.cos_clamp > 0 && c.cos_clamp < 0.1, "loss.cos_clamp = " + number_text(c.cos_clamp) + " violates in (0, 0.1)");
  if (problems.tellp() > 0) throw std::invalid_argument(problems.str());
}

namespace {

torch::Tensor normalized(const torch::Tensor& v) {  // [.., 3], finite for zero vectors
  return v / v.norm(2, -1, true).clamp_min(1e-12);
}

// The target point map [B, h*w, 3] (row-major over h x w) sampled at source pixel + flow, and
// where the sample is valid (all four bilinear neighbours carry depth).
std::pair<torch::Tensor, torch::Tensor> sample_target_points(const DenseDirection& target, const torch::Tensor& flow) {
  const int64_t b = flow.size(0), h = flow.size(2), w = flow.size(3);
  const auto grid = pixel_grid(h, w, flow.options()).unsqueeze(0) + flow.permute({0, 2, 3, 1});  // [B, h, w, 2]
  const double sx = w > 1 ? 2.0 / static_cast<double>(w - 1) : 0.0, sy = h > 1 ? 2.0 / static_cast<double>(h - 1) : 0.0;
  const auto normalized_grid =
      torch::stack({grid.select(3, 0) * sx - 1.0, grid.select(3, 1) * sy - 1.0}, 3).nan_to_num(0.0, 2.0, -2.0);
  const auto options = F::GridSampleFuncOptions().mode(torch::kBilinear).padding_mode(torch::kZeros).align_corners(true);
  const auto points_map = target.points.view({b, h, w, 3}).permute({0, 3, 1, 2});  // [B, 3, h, w]
  const auto valid_map = target.valid.view({b, 1, h, w}).to(flow.scalar_type());
  const auto points = F::grid_sample(points_map, normalized_grid, options).flatten(2).transpose(1, 2);  // [B, h*w, 3]
  const auto valid = F::grid_sample(valid_map, normalized_grid, options).flatten(1) > 0.999;             // [B, h*w]
  return {points, valid};
}

void check_pose(const torch::Tensor& T, int64_t b) {
  TORCH_CHECK(T.defined() && T.dim() == 3 && T.size(0) == b && T.size(1) == 4 && T.size(2) == 4,
              "supervised_loss: expected T_next_cur [", b, ", 4, 4], got ", T.defined() ? T.sizes() : c10::IntArrayRef{});
}

// Logged beside the loss: how often the solver gave up, and how many pixels carry a correspondence.
void record_diagnostics(const SfvoOutput& out, loss::LossTerms& terms) {
  const auto share = [](const torch::Tensor& mask) { return mask.to(torch::kFloat32).mean().detach(); };
  terms.record("solver_invalid", 1.0 - share(out.pose.valid));
  terms.record("valid_fwd", share(out.correspondences.forward.valid));
  terms.record("valid_bwd", share(out.correspondences.backward.valid));
}

loss::CorrespondenceInputs correspondence_inputs(const SfvoInputs& in, const SfvoOutput& out) {
  loss::CorrespondenceInputs c;
  c.left_t = in.left_t / 255.0;
  c.right_t = in.right_t / 255.0;
  c.left_t1 = in.left_t1 / 255.0;
  c.right_t1 = in.right_t1 / 255.0;
  c.flow_forward = out.flow_forward;
  c.flow_backward = out.flow_backward;
  c.disparity_t = out.disparity_t;
  c.disparity_t1 = out.disparity_t1;
  return c;
}

}  // namespace

loss::ConfidenceDirection confidence_direction(const DenseDirection& direction, const DenseDirection& target,
                                               const torch::Tensor& flow, const torch::Tensor& w_rotation,
                                               const torch::Tensor& w_translation, const torch::Tensor& R_gt,
                                               const torch::Tensor& t_gt) {
  loss::ConfidenceDirection d;
  const auto X_src = direction.points.detach();                    // [B, N, 3]
  const auto [X_tgt, target_valid] = sample_target_points(target, flow.detach());
  d.X_src = X_src;
  d.X_tgt = X_tgt.detach();
  d.mask = (direction.valid & target_valid).to(X_src.scalar_type());  // [B, N]
  d.w_rotation = w_rotation.flatten(1);
  d.w_translation = (w_translation.defined() ? w_translation : w_rotation).flatten(1);
  d.R_gt = R_gt;
  d.t_gt = t_gt;
  const auto bearings = direction.bearings.detach();
  const auto X_hat = torch::matmul(X_src, R_gt.transpose(1, 2)) + t_gt.unsqueeze(1);  // [B, N, 3]
  const auto on_ray = (bearings * X_hat).sum(-1, true) * bearings;                      // [B, N, 3]
  d.a = normalized(X_src);
  d.c = normalized(on_ray - t_gt.unsqueeze(1));
  return d;
}

namespace {

// The maps' logs for loss.reference_form = "log_weight"; coupled heads share one map, as the weights do.
void attach_log_weights(loss::ConfidenceDirection& d, const torch::Tensor& log_rotation,
                        const torch::Tensor& log_translation) {
  if (!log_rotation.defined()) return;
  d.log_w_rotation = log_rotation.flatten(1);
  d.log_w_translation = (log_translation.defined() ? log_translation : log_rotation).flatten(1);
}

}  // namespace

loss::LossTerms supervised_loss(const SfvoInputs& in, const SfvoOutput& out, const torch::Tensor& T_next_cur,
                                const loss::SfvoLossOptions& options) {
  const int64_t b = in.left_t.size(0);
  check_pose(T_next_cur, b);
  const auto T = T_next_cur.to(out.pose.R_next_cur.options());  // [B, 4, 4]
  const auto T_inv = se3_inverse(T);
  const auto& maps = out.confidence;
  const auto& corr = out.correspondences;

  loss::SfvoLossInputs inputs;
  inputs.correspondence = correspondence_inputs(in, out);
  inputs.R_pred = out.pose.R_next_cur;
  inputs.t_pred = out.pose.t_next_cur;
  inputs.R_gt = rotation_of(T);
  inputs.t_gt = translation_of(T);
  inputs.confidence_forward = confidence_direction(corr.forward, corr.backward, out.flow_forward, maps.rotation_forward,
                                                   maps.translation_forward, inputs.R_gt, inputs.t_gt);
  inputs.confidence_backward =
      confidence_direction(corr.backward, corr.forward, out.flow_backward, maps.rotation_backward,
                           maps.translation_backward, rotation_of(T_inv), translation_of(T_inv));
  attach_log_weights(inputs.confidence_forward, maps.log_rotation_forward, maps.log_translation_forward);
  attach_log_weights(inputs.confidence_backward, maps.log_rotation_backward, maps.log_translation_backward);
  loss::LossTerms terms = loss::sfvo_loss(inputs, options);
  record_diagnostics(out, terms);
  return terms;
}

namespace {

// The flow that the motion T_tgt_src and the source depth induce on the source pixels, and where it
// is defined (valid depth, in front of the target camera). Shapes: [B, 2, h, w], [B, 1, h, w].
std::pair<torch::Tensor, torch::Tensor> rigid_flow(const DenseDirection& source, const torch::Tensor& R,
                                                   const torch::Tensor& t, const torch::Tensor& intrinsics, int64_t h,
                                                   int64_t w) {
  const int64_t b = R.size(0);
  const auto X_tgt = torch::matmul(source.points, R.transpose(1, 2)) + t.unsqueeze(1);  // [B, h*w, 3]
  const auto projection = project(X_tgt, intrinsics, 1e-3);
  const auto pixels = pixel_grid(h, w, X_tgt.options()).view({1, h * w, 2});
  const auto flow = (projection.pixels - pixels).transpose(1, 2).reshape({b, 2, h, w});
  const auto valid = (source.valid & projection.in_front).view({b, 1, h, w});
  return {torch::where(valid, flow, torch::zeros_like(flow)), valid};
}

}  // namespace

loss::LossTerms self_supervised_loss(const SfvoInputs& in, const SfvoOutput& out, const ObjectiveOptions& options) {
  const int64_t h = out.flow_forward.size(2), w = out.flow_forward.size(3);
  loss::LossTerms terms;
  const auto c = correspondence_inputs(in, out);
  terms.add_all("corr/", loss::correspondence_loss(c, options.terms.correspondence));

  const auto& R = out.pose.R_next_cur;
  const auto& t = out.pose.t_next_cur;
  const auto R_inv = R.transpose(1, 2);
  const auto t_inv = -torch::matmul(R_inv, t.unsqueeze(2)).squeeze(2);
  const auto [flow_fw, valid_fw] = rigid_flow(out.correspondences.forward, R, t, out.intrinsics, h, w);
  const auto [flow_bw, valid_bw] = rigid_flow(out.correspondences.backward, R_inv, t_inv, out.intrinsics, h, w);
  const double lambda = options.photometric_weight;
  terms.add("photo/fwd", lambda * loss::flow_warp_loss(c.left_t, c.left_t1, flow_fw, valid_fw, options.terms.correspondence));
  terms.add("photo/bwd", lambda * loss::flow_warp_loss(c.left_t1, c.left_t, flow_bw, valid_bw, options.terms.correspondence));

  const auto& maps = out.confidence;
  const auto& conf = options.terms.confidence;
  auto reference = [&](const std::string& direction, const std::string& kind, const torch::Tensor& map,
                       const torch::Tensor& log_map, const DenseDirection& d) {
    loss::add_reference_term(terms, "conf/" + direction + "/", kind, map.flatten(1),
                             log_map.defined() ? log_map.flatten(1) : log_map, d.valid.to(map.scalar_type()), conf,
                             "self_supervised_loss", "the network's log maps (" + direction + ", " + kind + ")");
  };
  reference("fwd", "r", maps.rotation_forward, maps.log_rotation_forward, out.correspondences.forward);
  reference("bwd", "r", maps.rotation_backward, maps.log_rotation_backward, out.correspondences.backward);
  if (maps.translation_forward.defined()) {
    reference("fwd", "t", maps.translation_forward, maps.log_translation_forward, out.correspondences.forward);
    reference("bwd", "t", maps.translation_backward, maps.log_translation_backward, out.correspondences.backward);
  }
  record_diagnostics(out, terms);
  return terms;
}

namespace {

// How many times the targets' resolution is the output's (8 for the network's 1/8 grid).
int64_t target_factor(const SfvoOutput& output, const DenseTargets& targets, const char* caller) {
  const int64_t factor = targets.disparity.size(2) / output.disparity_t.size(2);
  TORCH_CHECK(factor >= 1 && output.disparity_t.size(2) * factor == targets.disparity.size(2) &&
                  output.disparity_t.size(3) * factor == targets.disparity.size(3),
              caller, ": expected targets at an integer multiple of the output's ", output.disparity_t.sizes(), ", got ",
              targets.disparity.sizes());
  return factor;
}

}  // namespace

loss::LossTerms correspondence_supervision_loss(const SfvoOutput& output, const DenseTargets& targets, double weight,
                                                double matching_weight) {
  const int64_t factor = target_factor(output, targets, "correspondence_supervision_loss");
  loss::LossTerms terms;
  auto term = [&](const char* name, const torch::Tensor& prediction, const torch::Tensor& matching,
                  const torch::Tensor& field, const torch::Tensor& valid) {
    const auto target = loss::reduce_field(field.to(prediction.scalar_type()), valid, factor);
    terms.add(std::string("epe/") + name, weight * loss::end_point_error(prediction, target.values, target.valid));
    // The error a zero field would score (the mean length of the target): whether a small error
    // is a measured one shows only beside it, e.g. on slow EuRoC-like motion, where the flow at
    // 1/8 is a fraction of a pixel.
    terms.record(std::string("epe_zero/") + name,
                 loss::end_point_error(torch::zeros_like(target.values), target.values, target.valid).detach());
    if (!matching.defined()) return;
    const auto matching_error = loss::end_point_error(matching, target.values, target.valid);
    const auto key = std::string("epe/") + name + "_matching";
    if (matching_weight > 0) {
      terms.add(key, weight * matching_weight * matching_error);
    } else {
      terms.record(key, matching_error.detach());
    }
  };
  term("stereo_t", output.disparity_t, output.disparity_t_matching, targets.disparity, targets.disparity_valid);
  term("flow_fwd", output.flow_forward, output.flow_forward_matching, targets.flow_forward, targets.flow_forward_valid);
  term("flow_bwd", output.flow_backward, output.flow_backward_matching, targets.flow_backward,
       targets.flow_backward_valid);
  return terms;
}

loss::LossTerms flow_gain_loss(const SfvoOutput& output, const DenseTargets& targets, double weight) {
  const int64_t factor = target_factor(output, targets, "flow_gain_loss");
  loss::LossTerms terms;
  auto term = [&](const char* name, const torch::Tensor& prediction, const torch::Tensor& field, const torch::Tensor& valid) {
    const auto target = loss::reduce_field(field.to(prediction.scalar_type()), valid, factor);
    terms.add(std::string("gain_shortfall/") + name, weight * loss::gain_shortfall(prediction, target.values, target.valid));
  };
  term("flow_fwd", output.flow_forward, targets.flow_forward, targets.flow_forward_valid);
  term("flow_bwd", output.flow_backward, targets.flow_backward, targets.flow_backward_valid);
  return terms;
}

loss::LossTerms objective(const SfvoInputs& inputs, const SfvoOutput& output, const torch::Tensor& T_next_cur,
                          const ObjectiveOptions& options, const DenseTargets* targets) {
  loss::LossTerms terms = options.supervision == Supervision::kSelf
                              ? self_supervised_loss(inputs, output, options)
                              : supervised_loss(inputs, output, T_next_cur, options.terms);
  const bool complete = targets != nullptr && targets->disparity.defined() && targets->disparity_valid.defined() &&
                        targets->flow_forward.defined() && targets->flow_forward_valid.defined() &&
                        targets->flow_backward.defined() && targets->flow_backward_valid.defined();
  for (const auto& [key, weight] : {std::pair{"correspondence_supervision_weight", options.correspondence_supervision_weight},
                                    std::pair{"flow_gain_weight", options.flow_gain_weight}}) {
    if (weight > 0 && !complete) {
      throw std::invalid_argument(std::string("loss.") + key +
                                  " > 0: expected dense ground-truth disparity and forward and backward flow in every "
                                  "training sample (sfvo_synth data with stride 1), got a batch without them");
    }
  }
  if (options.correspondence_supervision_weight > 0) {
    terms.add_all("", correspondence_supervision_loss(output, *targets, options.correspondence_supervision_weight,
                                                      options.correspondence_matching_weight));
  }
  if (options.flow_gain_weight > 0) terms.add_all("", flow_gain_loss(output, *targets, options.flow_gain_weight));
  return terms;
}

}  // namespace sfvo::model
