#include "sfvo/pipeline/correspondence_source.h"

namespace sfvo::pipeline {

Correspondences compact_direction(const torch::Tensor& points, const torch::Tensor& bearings, const torch::Tensor& valid,
                                  const torch::Tensor& confidence, int64_t max_points,
                                  const torch::Tensor& translation_confidence) {
  TORCH_CHECK(points.dim() == 3 && points.size(0) == 1, "compact_direction: expected points [1, HW, 3], got ",
              points.sizes());
  const auto keep = valid[0] & torch::isfinite(confidence[0]) & (confidence[0] > 0);  // [HW]
  auto index = keep.nonzero().squeeze(1);                                                // [N]
  if (max_points > 0 && index.size(0) > max_points) {
    // Evenly spaced over the valid pixels: deterministic, and it keeps the image coverage.
    const auto pick = torch::linspace(0, static_cast<double>(index.size(0) - 1), max_points,
                                      torch::TensorOptions().dtype(torch::kFloat64))
                          .round()
                          .to(torch::kLong);
    index = index.index_select(0, pick);
  }
  Correspondences out;
  out.points = points[0].index_select(0, index).unsqueeze(0);
  out.bearings = bearings[0].index_select(0, index).unsqueeze(0);
  out.rotation_weights = confidence[0].index_select(0, index).unsqueeze(0).clamp(0.0, 1.0);
  if (translation_confidence.defined()) {
    out.translation_weights =
        translation_confidence[0].index_select(0, index).unsqueeze(0).clamp(0.0, 1.0).nan_to_num(0.0);
  }
  return out;
}

}  // namespace sfvo::pipeline
