#include "sfvo/geometry/stereo_camera.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace sfvo {

StereoCamera StereoCamera::scaled(double scale_x, double scale_y) const {
  StereoCamera out = *this;
  out.fx = fx * scale_x;
  out.fy = fy * scale_y;
  out.cx = (cx + 0.5) * scale_x - 0.5;
  out.cy = (cy + 0.5) * scale_y - 0.5;
  return out;
}

StereoCamera StereoCamera::cropped(double left, double top) const {
  StereoCamera out = *this;
  out.cx = cx - left;
  out.cy = cy - top;
  return out;
}

torch::Tensor StereoCamera::intrinsics(torch::Dtype dtype) const {
  return torch::tensor({fx, fy, cx, cy}, torch::TensorOptions().dtype(torch::kFloat64)).to(dtype);
}

void StereoCamera::validate() const {
  auto check_positive = [](double value, const char* name) {
    if (!std::isfinite(value) || value <= 0.0) {
      throw std::invalid_argument(std::string("StereoCamera.") + name + " = " + std::to_string(value) +
                                  " violates finite and > 0");
    }
  };
  check_positive(fx, "fx");
  check_positive(fy, "fy");
  check_positive(baseline_m, "baseline_m");
  if (!std::isfinite(cx) || !std::isfinite(cy)) {
    throw std::invalid_argument("StereoCamera.cx/cy must be finite, got " + std::to_string(cx) + ", " + std::to_string(cy));
  }
}

}  // namespace sfvo
