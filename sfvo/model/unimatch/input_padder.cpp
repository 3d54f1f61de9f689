#include "sfvo/model/unimatch/input_padder.h"

namespace sfvo::unimatch {

InputPadder::InputPadder(int64_t height, int64_t width, int64_t divisor) : height_(height), width_(width) {
  TORCH_CHECK(height > 0 && width > 0 && divisor > 0, "InputPadder: expected positive sizes, got ", height, "x", width,
              " and divisor ", divisor);
  const int64_t pad_h = (divisor - height % divisor) % divisor;
  const int64_t pad_w = (divisor - width % divisor) % divisor;
  left_ = pad_w / 2;
  right_ = pad_w - left_;
  top_ = pad_h / 2;
  bottom_ = pad_h - top_;
}

torch::Tensor InputPadder::pad(const torch::Tensor& image) const {
  TORCH_CHECK(image.dim() >= 3 && image.size(-2) == height_ && image.size(-1) == width_,
              "InputPadder: expected [..., ", height_, ", ", width_, "], got ", image.sizes());
  if (left_ + right_ + top_ + bottom_ == 0) return image;
  namespace F = torch::nn::functional;
  return F::pad(image, F::PadFuncOptions({left_, right_, top_, bottom_}).mode(torch::kReplicate));
}

torch::Tensor InputPadder::unpad(const torch::Tensor& padded) const {
  TORCH_CHECK(padded.dim() >= 2 && padded.size(-2) == height_ + top_ + bottom_ &&
                  padded.size(-1) == width_ + left_ + right_,
              "InputPadder: expected [..., ", height_ + top_ + bottom_, ", ", width_ + left_ + right_, "], got ",
              padded.sizes());
  return padded.narrow(-2, top_, height_).narrow(-1, left_, width_);
}

}  // namespace sfvo::unimatch
