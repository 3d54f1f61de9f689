#include "sfvo/dataset/rectification.h"

#include "sfvo/core/error.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace sfvo::dataset {
namespace {

cv::Mat K_of(const RawCameraModel& c) {
  return (cv::Mat_<double>(3, 3) << c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0);
}

Eigen::Matrix3d to_eigen(const cv::Mat& R) {
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out(r, c) = R.at<double>(r, c);
  }
  return out;
}

}  // namespace

StereoRectifier::StereoRectifier(const RawCameraModel& left, const RawCameraModel& right,
                                 const Eigen::Isometry3d& T_left_right, const std::string& source) {
  if (left.size != right.size) {
    throw_input_error(source, 0, "left and right cameras of one resolution",
                      std::to_string(left.size.width) + "x" + std::to_string(left.size.height) + " and " +
                          std::to_string(right.size.width) + "x" + std::to_string(right.size.height));
  }
  // OpenCV wants the transform taking left-camera points into the right camera.
  const Eigen::Isometry3d T_right_left = T_left_right.inverse();
  if (std::abs(T_right_left.translation().x()) < std::abs(T_right_left.translation().y())) {
    throw_input_error(source, 0, "a horizontal stereo pair (|t_x| >= |t_y|)",
                      "t = (" + std::to_string(T_right_left.translation().x()) + ", " +
                          std::to_string(T_right_left.translation().y()) + ", " +
                          std::to_string(T_right_left.translation().z()) + ")");
  }
  cv::Mat R(3, 3, CV_64F), T(3, 1, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R.at<double>(r, c) = T_right_left.linear()(r, c);
    T.at<double>(r) = T_right_left.translation()(r);
  }
  const cv::Mat K0 = K_of(left), K1 = K_of(right);
  const cv::Mat D0(left.distortion, true), D1(right.distortion, true);
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(K0, D0.reshape(1, 1), K1, D1.reshape(1, 1), left.size, R, T, R1, R2, P1, P2, Q,
                    cv::CALIB_ZERO_DISPARITY, 0.0, left.size);
  camera_.fx = P1.at<double>(0, 0);
  camera_.fy = P1.at<double>(1, 1);
  camera_.cx = P1.at<double>(0, 2);
  camera_.cy = P1.at<double>(1, 2);
  camera_.baseline_m = -P2.at<double>(0, 3) / P2.at<double>(0, 0);
  if (!(camera_.fx > 0.0) || !(camera_.fy > 0.0) || !(camera_.baseline_m > 0.0) || !std::isfinite(camera_.cx) ||
      !std::isfinite(camera_.cy)) {
    throw_input_error(source, 0, "a rectifiable pair with the right camera on the +x side",
                      "rectified fx " + std::to_string(camera_.fx) + ", baseline " + std::to_string(camera_.baseline_m));
  }
  R_left_ = to_eigen(R1);
  R_right_ = to_eigen(R2);
  cv::initUndistortRectifyMap(K0, D0, R1, P1, left.size, CV_32FC1, map_left_x_, map_left_y_);
  cv::initUndistortRectifyMap(K1, D1, R2, P2, right.size, CV_32FC1, map_right_x_, map_right_y_);
}

Eigen::Isometry3d StereoRectifier::T_raw_rect_left() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R_left_.transpose();
  return T;
}

cv::Mat StereoRectifier::rectify_left(const cv::Mat& raw) const {
  cv::Mat out;
  cv::remap(raw, out, map_left_x_, map_left_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return out;
}

cv::Mat StereoRectifier::rectify_right(const cv::Mat& raw) const {
  cv::Mat out;
  cv::remap(raw, out, map_right_x_, map_right_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return out;
}

}  // namespace sfvo::dataset
