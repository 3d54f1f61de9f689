#include <catch2/catch.hpp>

#include <random>

#include "sfvo/core/error.h"
#include "sfvo/eval/umeyama.h"

using sfvo::eval::umeyama_alignment;

namespace {

Eigen::Matrix3Xd random_points(int n, std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 5.0);
  Eigen::Matrix3Xd points(3, n);
  for (int i = 0; i < n; ++i) points.col(i) = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  return points;
}

}  // namespace

TEST_CASE("Umeyama recovers the exact similarity from noise-free points", "[eval][umeyama]") {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3Xd source = random_points(30, rng);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.2 + 0.15 * trial, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
    const Eigen::Vector3d t(3, -1, 7);
    const double scale = 0.5 + 0.1 * trial;
    const Eigen::Matrix3Xd target = ((scale * R) * source).colwise() + t;
    const auto fit = umeyama_alignment(source, target, true);
    CHECK((fit.R - R).norm() < 1e-10);
    CHECK((fit.t - t).norm() < 1e-9);
    CHECK(fit.scale == Approx(scale).epsilon(1e-12));
    const auto rigid = umeyama_alignment(source, ((R * source).colwise() + t).eval(), false);
    CHECK((rigid.R - R).norm() < 1e-10);
    CHECK(rigid.scale == 1.0);
  }
}

TEST_CASE("Umeyama returns a proper rotation for mirrored points", "[eval][umeyama]") {
  std::mt19937 rng(3);
  const Eigen::Matrix3Xd source = random_points(10, rng);
  Eigen::Matrix3Xd target = source;
  target.row(2) *= -1.0;  // a reflection: the best orthogonal fit has det -1
  const auto fit = umeyama_alignment(source, target, false);
  CHECK(fit.R.determinant() == Approx(1.0).epsilon(1e-12));
  CHECK((fit.R.transpose() * fit.R - Eigen::Matrix3d::Identity()).norm() < 1e-12);
  // Points on the axes at +-1, +-5, +-3 mirrored in z: the cross-covariance is diag(1/3, 25/3, -3),
  // and of the proper rotations the half turn about y, diag(-1, 1, -1), fits best (it gives up x,
  // the axis of least spread): trace(R^T Sigma) = 11, against 17/3 for the identity.
  Eigen::Matrix3Xd axes(3, 6);
  axes << 1, -1, 0, 0, 0, 0,  //
      0, 0, 5, -5, 0, 0,      //
      0, 0, 0, 0, 3, -3;
  Eigen::Matrix3Xd mirrored = axes;
  mirrored.row(2) *= -1.0;
  const auto half_turn = umeyama_alignment(axes, mirrored, false);
  CHECK((half_turn.R - Eigen::Vector3d(-1.0, 1.0, -1.0).asDiagonal().toDenseMatrix()).norm() < 1e-12);
  CHECK(half_turn.t.norm() < 1e-12);
}

TEST_CASE("Umeyama on collinear or too few points is an input error", "[eval][umeyama]") {
  Eigen::Matrix3Xd line(3, 5);
  for (int i = 0; i < 5; ++i) line.col(i) = Eigen::Vector3d(i, 2.0 * i, 0.0);
  CHECK_THROWS_AS(umeyama_alignment(line, line, false), sfvo::InputError);
  CHECK_THROWS_WITH(umeyama_alignment(line.leftCols(2), line.leftCols(2), false),
                    "alignment: expected at least 3 matched poses, got 2");
}
