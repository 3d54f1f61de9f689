#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <random>

#include "sfvo/eval/rotation_angle.h"

using sfvo::eval::rotation_angle_rad;

TEST_CASE("rotation angle equals the axis-angle magnitude over [0, pi]", "[eval][rotation]") {
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  for (double angle : {0.0, 1e-12, 1e-8, 1e-4, 0.01, 0.5, 1.0, 2.0, 3.0, M_PI - 1e-6, M_PI}) {
    for (int trial = 0; trial < 10; ++trial) {
      const Eigen::Vector3d axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
      const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
      CHECK(rotation_angle_rad(R) == Approx(angle).margin(1e-12 + 1e-12 * angle));
    }
  }
}

TEST_CASE("rotation angle keeps precision where acos of the trace loses it", "[eval][rotation]") {
  // At 1e-7 rad, (tr - 1) / 2 = 1 - 5e-15 keeps only a few bits and acos is off by about 1%.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(1e-7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  CHECK(std::abs(std::acos(std::min(1.0, 0.5 * (R.trace() - 1.0))) - 1e-7) > 1e-10);
  CHECK(rotation_angle_rad(R) == Approx(1e-7).epsilon(1e-9));
}
