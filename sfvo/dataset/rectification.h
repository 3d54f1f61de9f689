#pragma once

#include "sfvo/geometry/stereo_camera.h"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <array>
#include <string>

namespace sfvo::dataset {

/// One raw (unrectified) camera: pinhole intrinsics and radial-tangential distortion (k1, k2, p1, p2).
struct RawCameraModel {
  cv::Size size;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  std::array<double, 4> distortion{0.0, 0.0, 0.0, 0.0};
};

/// Rectification of a raw stereo pair, computed once (OpenCV stereoRectify with zero disparity at
/// infinity and alpha 0, so every output pixel is valid) and applied per frame by remapping.
/// Frames: R_rect_raw rotates raw-camera points into the rectified camera of the same side;
/// T_left_right comes in as the pose of the right camera in the left one.
class StereoRectifier {
 public:
  /// Throws InputError naming `source` when the cameras are stacked vertically or the rectified
  /// camera is degenerate.
  StereoRectifier(const RawCameraModel& left, const RawCameraModel& right, const Eigen::Isometry3d& T_left_right,
                  const std::string& source);

  /// Rectified intrinsics and baseline at the raw image size.
  const StereoCamera& camera() const { return camera_; }
  /// Rotation from the raw left camera into the rectified left camera (p_rect = R p_raw).
  const Eigen::Matrix3d& R_rect_left() const { return R_left_; }
  const Eigen::Matrix3d& R_rect_right() const { return R_right_; }
  /// Pose of the rectified left camera in the raw left camera (a pure rotation).
  Eigen::Isometry3d T_raw_rect_left() const;

  cv::Mat rectify_left(const cv::Mat& raw) const;
  cv::Mat rectify_right(const cv::Mat& raw) const;

 private:
  StereoCamera camera_;
  Eigen::Matrix3d R_left_, R_right_;
  cv::Mat map_left_x_, map_left_y_, map_right_x_, map_right_y_;
};

}  // namespace sfvo::dataset
