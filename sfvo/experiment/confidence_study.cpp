#include "sfvo/experiment/confidence_study.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "sfvo/core/error.h"
#include "sfvo/experiment/sfvo_task.h"
#include "sfvo/geometry/se3.h"
#include "sfvo/loss/confidence_loss.h"
#include "sfvo/model/sfvo_objective.h"

namespace sfvo::experiment {
namespace {

namespace F = torch::nn::functional;

// [B, C, H, W] -> [B, C, H/f, W/f] by block averages.
torch::Tensor area_down(const torch::Tensor& x, int64_t factor) {
  return F::avg_pool2d(x.to(torch::kFloat32), F::AvgPool2dFuncOptions(factor).stride(factor));
}

// A [1, 1, h, w] map as a colour image of `size`, scaled to [lo, hi].
cv::Mat colour_map(const torch::Tensor& map, double lo, double hi, const cv::Size& size) {
  const auto m = ((map[0][0].to(torch::kFloat32) - lo) / (hi - lo)).clamp(0, 1).mul(255).to(torch::kUInt8).contiguous();
  cv::Mat gray(static_cast<int>(m.size(0)), static_cast<int>(m.size(1)), CV_8UC1, m.data_ptr<uint8_t>());
  cv::Mat resized, coloured;
  cv::resize(gray, resized, size, 0, 0, cv::INTER_NEAREST);
  cv::applyColorMap(resized, coloured, cv::COLORMAP_VIRIDIS);
  return coloured;
}

void label(cv::Mat& image, const std::string& text) {
  cv::rectangle(image, {0, 0}, {9 * static_cast<int>(text.size()) + 12, 24}, cv::Scalar(255, 255, 255), cv::FILLED);
  cv::putText(image, text, {6, 17}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

void outline(cv::Mat& image, const torch::Tensor& mask) {
  const auto m = mask[0][0].to(torch::kUInt8).mul(255).contiguous();
  cv::Mat small(static_cast<int>(m.size(0)), static_cast<int>(m.size(1)), CV_8UC1, m.data_ptr<uint8_t>());
  cv::Mat big;
  cv::resize(small, big, image.size(), 0, 0, cv::INTER_NEAREST);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(big, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::drawContours(image, contours, -1, cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
}

// The drawn pair's panels, stacked: image, depth, rotation and (decoupled) translation weights.
cv::Mat draw_pair(const dataset::StereoPairBatch& batch, const model::ConfidenceMaps& c, const torch::Tensor& depth,
                  const torch::Tensor& depth_valid, const torch::Tensor& moving) {
  const cv::Size panel(static_cast<int>(batch.left.size(3) * 2), static_cast<int>(batch.left.size(2) * 2));
  const auto rgb = batch.left[0].permute({1, 2, 0}).clamp(0, 255).to(torch::kUInt8).contiguous();
  cv::Mat image(static_cast<int>(rgb.size(0)), static_cast<int>(rgb.size(1)), CV_8UC3, rgb.data_ptr<uint8_t>());
  cv::Mat left;
  cv::cvtColor(image, left, cv::COLOR_RGB2BGR);
  cv::resize(left, left, panel, 0, 0, cv::INTER_AREA);
  outline(left, moving);
  label(left, "left image t (red: moving objects)");
  const auto log_depth = torch::where(depth_valid, depth.clamp_min(1e-3).log(), torch::zeros_like(depth));
  const double lo = log_depth.masked_select(depth_valid).min().item<double>();
  const double hi = log_depth.masked_select(depth_valid).max().item<double>();
  cv::Mat depth_panel = colour_map(log_depth, lo, hi, panel);
  label(depth_panel, "ground-truth depth at 1/8 (log; bright = far)");
  cv::Mat rotation_panel = colour_map(c.rotation_forward, 0, 1, panel);
  outline(rotation_panel, moving);
  label(rotation_panel, "rotation weight, forward (0..1)");
  std::vector<cv::Mat> column = {left, depth_panel, rotation_panel};
  if (c.translation_forward.defined()) {
    cv::Mat translation_panel = colour_map(c.translation_forward, 0, 1, panel);
    outline(translation_panel, moving);
    label(translation_panel, "translation weight, forward (0..1)");
    column.push_back(translation_panel);
  }
  cv::Mat stacked;
  cv::vconcat(column, stacked);
  return stacked;
}

}  // namespace

torch::Tensor moving_pixels(const torch::Tensor& depth, const torch::Tensor& flow, const torch::Tensor& intrinsics,
                            const torch::Tensor& T_next_cur, double threshold_px) {
  TORCH_CHECK(depth.dim() == 4 && depth.size(0) == 1 && depth.size(1) == 1, "moving_pixels: expected depth [1, 1, H, W], got ",
              depth.sizes());
  const int64_t H = depth.size(2), W = depth.size(3);
  TORCH_CHECK(flow.sizes() == torch::IntArrayRef({1, 2, H, W}), "moving_pixels: expected flow [1, 2, ", H, ", ", W, "], got ",
              flow.sizes());
  TORCH_CHECK(intrinsics.numel() == 4 && T_next_cur.numel() == 16,
              "moving_pixels: expected intrinsics [1, 4] and T_next_cur [1, 4, 4], got ", intrinsics.sizes(), " and ",
              T_next_cur.sizes());
  const auto k = intrinsics.to(torch::kFloat64).reshape({4});
  const double fx = k[0].item<double>(), fy = k[1].item<double>(), cx = k[2].item<double>(), cy = k[3].item<double>();
  const auto v = torch::arange(H, torch::kFloat64).view({H, 1}).expand({H, W});
  const auto u = torch::arange(W, torch::kFloat64).view({1, W}).expand({H, W});
  const auto Z = depth[0][0].to(torch::kFloat64);
  const auto X = torch::stack({(u - cx) / fx * Z, (v - cy) / fy * Z, Z}, 0).view({3, -1});  // [3, HW]
  const auto T = T_next_cur.to(torch::kFloat64).reshape({4, 4});
  const auto Xn = torch::matmul(T.narrow(0, 0, 3).narrow(1, 0, 3), X) + T.narrow(0, 0, 3).narrow(1, 3, 1);  // [3, HW]
  const auto z = Xn[2].clamp_min(1e-6);
  const auto du = (fx * Xn[0] / z + cx).view({H, W}) - u, dv = (fy * Xn[1] / z + cy).view({H, W}) - v;
  const auto f = flow[0].to(torch::kFloat64);
  const auto departure = ((f[0] - du).square() + (f[1] - dv).square()).sqrt();
  return (departure > threshold_px).logical_and(Xn[2].view({H, W}) > 0).view({1, 1, H, W});
}

void WeightRatio::add(const torch::Tensor& weights, const torch::Tensor& in_a, const torch::Tensor& in_b) {
  sum_a += weights.masked_select(in_a).sum().item<double>();
  sum_b += weights.masked_select(in_b).sum().item<double>();
  n_a += in_a.sum().item<int64_t>();
  n_b += in_b.sum().item<int64_t>();
}

double WeightRatio::mean_a() const { return n_a ? sum_a / static_cast<double>(n_a) : NAN; }
double WeightRatio::mean_b() const { return n_b ? sum_b / static_cast<double>(n_b) : NAN; }

void TranslationResiduals::add(const torch::Tensor& weights, const torch::Tensor& residual, const torch::Tensor& valid,
                               const torch::Tensor& moving, const torch::Tensor& near) {
  const int64_t n = valid.sum().item<int64_t>();
  if (n == 0) return;
  const auto statics = valid.logical_and(moving.logical_not());
  moving_static.add(residual, valid.logical_and(moving), statics);
  static_near_far.add(residual, statics.logical_and(near), statics.logical_and(near.logical_not()));
  const auto all_weights = weights.to(torch::kFloat64);
  const auto w = all_weights.masked_select(valid);
  const auto r = residual.to(torch::kFloat64).masked_select(valid);
  const double mass = w.sum().item<double>();
  const double square_mass = w.square().sum().item<double>();
  ++pairs;
  uniform_sum += r.mean().item<double>();
  // A head whose weights all underflowed: NaN rather than a 0/0 folded into a number.
  weighted_sum += mass > 0 ? (w * r).sum().item<double>() / mass : NAN;
  effective_share_sum += square_mass > 0 ? mass * mass / square_mass / static_cast<double>(n) : NAN;
  moving_mass += all_weights.masked_select(valid.logical_and(moving)).sum().item<double>();
  total_mass += mass;
}

double TranslationResiduals::weighted() const { return pairs ? weighted_sum / static_cast<double>(pairs) : NAN; }
double TranslationResiduals::uniform() const { return pairs ? uniform_sum / static_cast<double>(pairs) : NAN; }
double TranslationResiduals::effective_share() const {
  return pairs ? effective_share_sum / static_cast<double>(pairs) : NAN;
}
double TranslationResiduals::moving_share() const { return total_mass > 0 ? moving_mass / total_mass : NAN; }

nlohmann::json ConfidenceStudy::to_json() const {
  nlohmann::json figures = {
      {"sequence", sequence},
      {"pairs", pairs},
      {"pairs_with_moving_pixels", pairs_with_moving_pixels},
      {"moving_pixel_share", moving_pixel_share},
      {"rotation_weight_far", rotation_far_near.mean_a()},
      {"rotation_weight_near", rotation_far_near.mean_b()},
      {"rotation_far_over_near", rotation_far_near.ratio()},
      {"rotation_moving_over_static", rotation_moving_static.ratio()},
  };
  if (decoupled) {
    figures["translation_weight_near"] = translation_near_far.mean_a();
    figures["translation_weight_far"] = translation_near_far.mean_b();
    figures["translation_near_over_far"] = translation_near_far.ratio();
    figures["translation_moving_over_static"] = translation_moving_static.ratio();
    const auto& r = translation_residuals;
    figures["translation_residual_moving_m"] = r.moving_static.mean_a();
    figures["translation_residual_static_m"] = r.moving_static.mean_b();
    figures["translation_residual_static_near_m"] = r.static_near_far.mean_a();
    figures["translation_residual_static_far_m"] = r.static_near_far.mean_b();
    figures["translation_residual_weighted_m"] = r.weighted();
    figures["translation_residual_uniform_m"] = r.uniform();
    figures["translation_effective_share"] = r.effective_share();
    figures["translation_weight_share_moving"] = r.moving_share();
  }
  return figures;
}

ConfidenceStudy study_confidence(model::SfvoNetwork network, const dataset::StereoPairDataset& pairs, size_t count,
                                 const std::string& sequence_name, std::optional<size_t> drawn, cv::Mat* drawing) {
  count = std::min(count, pairs.size());
  if (count == 0 || (drawn && *drawn >= pairs.size())) {
    throw InputError(sequence_name + ": expected at least one pair and the drawn pair below " + std::to_string(pairs.size()));
  }
  const int64_t factor = network->options().flow.upsample_factor;
  torch::NoGradGuard no_grad;
  ConfidenceStudy study;
  study.sequence = sequence_name;
  study.pairs = count;
  const size_t last = drawn ? std::max(count, *drawn + 1) : count;
  for (size_t k = 0; k < last; ++k) {
    const bool measured = k < count, draw = drawn && k == *drawn && drawing != nullptr;
    if (!measured && !draw) continue;
    const auto batch = dataset::collate({pairs.get(k, 0)});
    if (!batch.depth.defined() || !batch.flow_fw.defined()) {
      throw InputError(sequence_name + ": expected dense ground truth (depth and forward flow) for pair " + std::to_string(k));
    }
    auto inputs = network_inputs(batch);
    inputs.solve = false;
    const auto out = network->forward(inputs);
    const auto& c = out.confidence;
    // 1/8 fields: depth where the whole block has depth; moving where most of the block moves.
    const auto depth_valid = area_down(batch.depth_valid, factor) > 0.999;
    const auto depth = area_down(batch.depth * batch.depth_valid, factor);
    const auto moving_full = moving_pixels(batch.depth, batch.flow_fw, batch.intrinsics, batch.T_next_cur)
                                 .logical_and(batch.depth_valid.to(torch::kBool))
                                 .logical_and(batch.flow_fw_valid.to(torch::kBool));
    const auto moving = area_down(moving_full, factor) > 0.5;
    const auto valid = out.correspondences.forward.valid.view_as(depth_valid).to(torch::kBool).logical_and(depth_valid);
    if (measured) {
      const auto median = depth.masked_select(valid).median();
      const auto far = valid.logical_and(depth > median), near = valid.logical_and(depth <= median);
      const auto statics = valid.logical_and(moving.logical_not()), movers = valid.logical_and(moving);
      study.rotation_far_near.add(c.rotation_forward, far.logical_and(statics), near.logical_and(statics));
      study.rotation_moving_static.add(c.rotation_forward, movers, statics);
      study.decoupled = c.translation_forward.defined();
      if (study.decoupled) {
        study.translation_near_far.add(c.translation_forward, near.logical_and(statics), far.logical_and(statics));
        study.translation_moving_static.add(c.translation_forward, movers, statics);
        // The residual L_conf^t weighs, from the network's own correspondences and the true motion.
        const auto T = batch.T_next_cur.to(out.correspondences.forward.points.scalar_type());
        const auto d = model::confidence_direction(out.correspondences.forward, out.correspondences.backward,
                                                   out.flow_forward, c.rotation_forward, c.translation_forward,
                                                   rotation_of(T), translation_of(T));
        const auto residual = loss::translation_residual(d.X_src, d.X_tgt, d.R_gt, d.t_gt).view_as(depth);
        const auto matched = valid.logical_and(d.mask.view_as(valid) > 0);
        study.translation_residuals.add(c.translation_forward, residual, matched, moving, depth <= median);
      }
      study.pairs_with_moving_pixels += movers.any().item<bool>() ? 1 : 0;
      study.moving_pixel_share += moving_full.to(torch::kFloat64).mean().item<double>() / static_cast<double>(count);
    }
    if (draw) *drawing = draw_pair(batch, c, depth, depth_valid, moving);
  }
  return study;
}

}  // namespace sfvo::experiment
