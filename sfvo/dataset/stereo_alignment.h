#pragma once

#include "sfvo/geometry/stereo_camera.h"

#include <opencv2/core.hpp>

#include <cstddef>
#include <limits>
#include <vector>

namespace sfvo::dataset {

/// One feature matched between the left and right image of a stereo pair (pixel coordinates).
struct StereoMatch {
  cv::Point2f left;
  cv::Point2f right;
  /// x_left − x_right: positive for a correctly ordered rectified pair.
  double disparity_px() const { return static_cast<double>(left.x) - right.x; }
  /// y_left − y_right: zero for a rectified pair.
  double row_offset_px() const { return static_cast<double>(left.y) - right.y; }
};

/// ORB features of the left image matched to the right image's (mutual best Hamming matches that
/// pass Lowe's ratio test), without any epipolar constraint, so that a pair that is not rectified,
/// or whose images are swapped, shows it. Accepts 8-bit gray or BGR images of one size; throws
/// std::invalid_argument otherwise.
std::vector<StereoMatch> match_stereo_features(const cv::Mat& left, const cv::Mat& right);

/// What the matches of some stereo pairs say about a rig's calibration.
struct StereoAlignment {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  size_t pairs = 0;    ///< pairs that were matched
  size_t matches = 0;  ///< matches over all pairs
  double median_abs_row_offset_px = kNaN;  ///< about 0 when rectified
  /// Of the matches with |disparity| above one pixel, the share with negative disparity: about 0
  /// when left and right are the right way round, near 1 when they are swapped.
  double negative_disparity_fraction = kNaN;
  double median_disparity_px = kNaN;  ///< over the matches with positive disparity
  double median_depth_m = kNaN;       ///< fx·baseline / median disparity: says whether the baseline's unit is metres
};

/// Summarises matches (of one or more pairs of the camera `camera`).
StereoAlignment summarise_stereo_matches(const std::vector<StereoMatch>& matches, size_t pairs,
                                         const StereoCamera& camera);

}  // namespace sfvo::dataset
