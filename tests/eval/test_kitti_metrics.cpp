#include <catch2/catch.hpp>

#include "sfvo/eval/kitti_metrics.h"

using sfvo::eval::Trajectory;

namespace {

// A straight drive along z with 1 m between poses; the estimate drives `scale` m per metre.
Trajectory straight(std::size_t poses, double scale) {
  Trajectory trajectory;
  for (std::size_t i = 0; i < poses; ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0, 0, scale * static_cast<double>(i));
    trajectory.T_w_c.push_back(T);
  }
  return trajectory;
}

}  // namespace

TEST_CASE("the KITTI metric of a 1% scale drift follows the devkit's segment rule", "[eval][kitti]") {
  const std::size_t poses = 1001;  // 1000 m
  const auto errors = sfvo::eval::kitti_odometry_errors(straight(poses, 1.0), straight(poses, 1.01));
  REQUIRE(errors.has_value());
  // By hand: a segment of length L from pose a ends at the first pose farther than L, i.e. L + 1 m
  // later, so its error is 0.01 (L + 1) / L; segments start every 10 poses while a + L + 1 <= 1000.
  double sum = 0.0;
  std::size_t count = 0;
  for (std::size_t a = 0; a < poses; a += 10)
    for (double L = 100; L <= 800; L += 100)
      if (static_cast<double>(a) + L + 1.0 <= 1000.0) sum += 0.01 * (L + 1.0) / L, ++count;
  CHECK(errors->segments == count);
  CHECK(errors->t_err_percent == Approx(100.0 * sum / static_cast<double>(count)).epsilon(1e-12));
  CHECK(errors->r_err_deg_per_100m == Approx(0.0).margin(1e-9));
}

TEST_CASE("the KITTI metric is undefined for a path shorter than 100 m", "[eval][kitti]") {
  CHECK_FALSE(sfvo::eval::kitti_odometry_errors(straight(100, 1.0), straight(100, 1.0)).has_value());
  CHECK(sfvo::eval::kitti_odometry_errors(straight(102, 1.0), straight(102, 1.0)).has_value());
}

TEST_CASE("the KITTI rotational error of a steady heading drift is the drift per metre", "[eval][kitti]") {
  const std::size_t poses = 1001;
  const Trajectory gt = straight(poses, 1.0);
  Trajectory est = gt;
  const double drift_rad_per_m = 1e-4;
  for (std::size_t i = 0; i < poses; ++i) {
    est.T_w_c[i].linear() =
        Eigen::AngleAxisd(drift_rad_per_m * static_cast<double>(i), Eigen::Vector3d::UnitY()).toRotationMatrix();
  }
  const auto errors = sfvo::eval::kitti_odometry_errors(gt, est);
  REQUIRE(errors.has_value());
  // A segment of length L spans L + 1 poses of 1 m: its heading error is drift (L + 1).
  double sum = 0.0;
  std::size_t count = 0;
  for (std::size_t a = 0; a < poses; a += 10)
    for (double L = 100; L <= 800; L += 100)
      if (static_cast<double>(a) + L + 1.0 <= 1000.0) sum += drift_rad_per_m * (L + 1.0) / L, ++count;
  const double expected_deg_per_100m = 100.0 * (180.0 / M_PI) * sum / static_cast<double>(count);
  CHECK(errors->r_err_deg_per_100m == Approx(expected_deg_per_100m).epsilon(1e-7));
}
