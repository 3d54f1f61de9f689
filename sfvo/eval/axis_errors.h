#pragma once

#include <Eigen/Core>

#include <cstddef>

#include "sfvo/eval/rpe.h"

namespace sfvo::eval {

/// The relative pose errors by axis of the camera frame. The mean is a bias that accumulates into
/// drift (a pitch error of the same sign in every frame); the correlations show errors that trade
/// against each other, such as yaw against sideways translation, which the image motion of mid-range
/// points barely tells apart. The squares of the three rmse of a kind sum to the square of that
/// kind's RPE rmse.
struct AxisErrors {
  std::size_t count = 0;  ///< pairs; everything below is 0 when it is 0
  Eigen::Vector3d rotation_mean_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotation_rmse_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d translation_mean_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d translation_rmse_m = Eigen::Vector3d::Zero();
  /// Pearson correlation of rotation error about axis i with translation error along axis j; NaN
  /// where either error is constant over the pairs (no correlation is defined), which the JSON
  /// report writes as null.
  Eigen::Matrix3d rotation_translation_correlation = Eigen::Matrix3d::Zero();
};

/// Throws std::invalid_argument when the per-axis lists differ in length.
AxisErrors axis_errors(const RelativePoseErrors& errors);

}  // namespace sfvo::eval
