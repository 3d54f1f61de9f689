#pragma once

#include <torch/torch.h>

namespace sfvo::unimatch {

/// Pads images to multiples of `divisor` by edge replication, centred (the official InputPadder,
/// 'sintel' mode), and crops outputs back. Shapes: any [..., H, W].
class InputPadder {
 public:
  InputPadder(int64_t height, int64_t width, int64_t divisor);

  /// [..., H, W] -> [..., H + pad_top + pad_bottom, W + pad_left + pad_right].
  torch::Tensor pad(const torch::Tensor& image) const;
  /// [..., H', W'] (padded size) -> [..., H, W].
  torch::Tensor unpad(const torch::Tensor& padded) const;

  int64_t left() const { return left_; }
  int64_t top() const { return top_; }

 private:
  int64_t height_, width_;
  int64_t left_, right_, top_, bottom_;
};

}  // namespace sfvo::unimatch
