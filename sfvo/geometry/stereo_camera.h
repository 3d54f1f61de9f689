#pragma once

#include <torch/torch.h>

namespace sfvo {

/// A rectified stereo pair: pinhole intrinsics of the left camera (the right one shares them) and
/// the baseline. Units: pixels and metres. Frames: the left camera's (x right, y down, z forward);
/// the right camera sits at +baseline_m along x.
struct StereoCamera {
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  double baseline_m = 0.0;

  /// The camera after resizing the images by (scale_x, scale_y), e.g. 1/8 for UniMatch's feature
  /// resolution. Pixel centres stay pixel centres: c' = (c + 0.5)·s − 0.5.
  StereoCamera scaled(double scale_x, double scale_y) const;

  /// The camera after cropping `left` columns and `top` rows off the image.
  StereoCamera cropped(double left, double top) const;

  /// [4] tensor fx, fy, cx, cy in the given dtype (CPU).
  torch::Tensor intrinsics(torch::Dtype dtype = torch::kFloat32) const;

  /// Throws std::invalid_argument naming the field when a value is non-finite or not positive.
  void validate() const;
};

}  // namespace sfvo
