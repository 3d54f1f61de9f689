#include "sfvo/loss/confidence_loss.h"

#include <cmath>

#include "sfvo/loss/masked_mean.h"

namespace sfvo::loss {
namespace {

void check_weights(const char* name, const torch::Tensor& w, const torch::Tensor& mask) {
  TORCH_CHECK(w.dim() == 2 && w.sizes() == mask.sizes(), name, ": expected w and mask [B, N], got ", w.sizes(),
              " and ", mask.sizes());
}

void check_points(const char* name, const char* what, const torch::Tensor& points, const torch::Tensor& w) {
  TORCH_CHECK(points.dim() == 3 && points.size(0) == w.size(0) && points.size(1) == w.size(1) && points.size(2) == 3,
              name, ": expected ", what, " [B, N, 3] with [B, N] = ", w.sizes(), ", got ", points.sizes());
}

void check_rotation(const char* name, const torch::Tensor& R, const torch::Tensor& w) {
  TORCH_CHECK(R.dim() == 3 && R.size(0) == w.size(0) && R.size(1) == 3 && R.size(2) == 3, name,
              ": expected R_gt [B, 3, 3] with B = ", w.size(0), ", got ", R.sizes());
}

// w * mask / (sum + eps) per sample, with masked entries exactly 0 (where, not multiply).
torch::Tensor normalized_weights(const torch::Tensor& w, const torch::Tensor& mask, double epsilon) {
  const torch::Tensor kept = torch::where(mask > 0, w, torch::zeros_like(w));  // [B, N]
  return kept / (kept.sum(1, true) + epsilon);
}

// Rotates [B, N, 3] points by [B, 3, 3].
torch::Tensor rotate(const torch::Tensor& R, const torch::Tensor& points) {
  return torch::matmul(points, R.transpose(1, 2));  // [B, N, 3]
}

// sum_i wbar_i e_i per sample, with e_i replaced by 0 where masked so a NaN there cannot leak.
torch::Tensor weighted_sum(const torch::Tensor& w_bar, const torch::Tensor& mask, const torch::Tensor& e) {
  return (w_bar * torch::where(mask > 0, e, torch::zeros_like(e))).sum(1);  // [B]
}

}  // namespace

torch::Tensor confidence_reference_loss(const torch::Tensor& w, const torch::Tensor& mask,
                                        const ConfidenceLossOptions& options) {
  check_weights("confidence_reference_loss", w, mask);
  return masked_mean(torch::relu(options.reference_margin - w), mask);
}

torch::Tensor confidence_log_reference_loss(const torch::Tensor& log_w, const torch::Tensor& mask,
                                            const ConfidenceLossOptions& options) {
  check_weights("confidence_log_reference_loss", log_w, mask);
  const double margin = options.reference_margin;
  if (margin <= 0) return masked_mean(torch::zeros_like(log_w), mask);
  return masked_mean(margin * torch::relu(std::log(margin) - log_w), mask);
}

void add_reference_term(LossTerms& terms, const std::string& prefix, const std::string& kind, const torch::Tensor& w,
                        const torch::Tensor& log_w, const torch::Tensor& mask, const ConfidenceLossOptions& options,
                        const char* caller, const std::string& needs) {
  if (options.reference_form == ReferenceForm::kWeight) {
    terms.add(prefix + "ref_" + kind, confidence_reference_loss(w, mask, options));
    return;
  }
  TORCH_CHECK(log_w.defined(), caller, ": loss.reference_form = \"log_weight\" needs ", needs,
              ", which were not given");
  terms.add(prefix + "logref_" + kind, confidence_log_reference_loss(log_w, mask, options));
  terms.record(prefix + "ref_" + kind, confidence_reference_loss(w, mask, options).detach());
}

torch::Tensor translation_residual(const torch::Tensor& X_src, const torch::Tensor& X_tgt, const torch::Tensor& R_gt,
                                   const torch::Tensor& t_gt) {
  const torch::Tensor difference = X_tgt - rotate(R_gt, X_src) - t_gt.unsqueeze(1);  // [B, N, 3]
  // |.| through a clamped square so a correspondence that already agrees (difference 0) has a
  // finite gradient.
  return difference.pow(2).sum(2).clamp_min(1e-20).sqrt();  // [B, N]
}

torch::Tensor confidence_translation_loss(const torch::Tensor& w, const torch::Tensor& mask, const torch::Tensor& X_src,
                                          const torch::Tensor& X_tgt, const torch::Tensor& R_gt,
                                          const torch::Tensor& t_gt, const ConfidenceLossOptions& options) {
  constexpr const char* kName = "confidence_translation_loss";
  check_weights(kName, w, mask);
  check_points(kName, "X_src", X_src, w);
  check_points(kName, "X_tgt", X_tgt, w);
  check_rotation(kName, R_gt, w);
  TORCH_CHECK(t_gt.dim() == 2 && t_gt.size(0) == w.size(0) && t_gt.size(1) == 3, kName,
              ": expected t_gt [B, 3] with B = ", w.size(0), ", got ", t_gt.sizes());
  const torch::Tensor distance = translation_residual(X_src, X_tgt, R_gt, t_gt);  // [B, N]
  const torch::Tensor w_bar = normalized_weights(w, mask, options.weight_epsilon);
  return torch::log1p(weighted_sum(w_bar, mask, distance)).mean();
}

torch::Tensor confidence_rotation_loss(const torch::Tensor& w, const torch::Tensor& mask, const torch::Tensor& a,
                                       const torch::Tensor& c, const torch::Tensor& R_gt,
                                       const ConfidenceLossOptions& options) {
  constexpr const char* kName = "confidence_rotation_loss";
  check_weights(kName, w, mask);
  check_points(kName, "a", a, w);
  check_points(kName, "c", c, w);
  check_rotation(kName, R_gt, w);
  const torch::Tensor cosine = (rotate(R_gt, a) * c).sum(2);                              // [B, N]
  const torch::Tensor angle = torch::acos(cosine.clamp(-1 + options.cos_clamp, 1 - options.cos_clamp));  // [B, N]
  const torch::Tensor w_bar = normalized_weights(w, mask, options.weight_epsilon);
  return weighted_sum(w_bar, mask, angle).mean();
}

LossTerms confidence_loss(const ConfidenceDirection& forward, const ConfidenceDirection& backward,
                          const ConfidenceLossOptions& options) {
  LossTerms terms;
  for (const auto& [name, d] : {std::pair<const char*, const ConfidenceDirection&>{"fwd", forward},
                                std::pair<const char*, const ConfidenceDirection&>{"bwd", backward}}) {
    const std::string prefix = std::string(name) + "/";
    const std::string needs = std::string("the log weights of direction ") + name +
                              " (ConfidenceDirection::log_w_translation, log_w_rotation)";
    add_reference_term(terms, prefix, "t", d.w_translation, d.log_w_translation, d.mask, options, "confidence_loss", needs);
    add_reference_term(terms, prefix, "r", d.w_rotation, d.log_w_rotation, d.mask, options, "confidence_loss", needs);
    terms.add(prefix + "trans",
              confidence_translation_loss(d.w_translation, d.mask, d.X_src, d.X_tgt, d.R_gt, d.t_gt, options));
    terms.add(prefix + "rot", confidence_rotation_loss(d.w_rotation, d.mask, d.a, d.c, d.R_gt, options));
  }
  return terms;
}

}  // namespace sfvo::loss
