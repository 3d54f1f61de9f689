#include <catch2/catch.hpp>

#include <limits>

#include "sfvo/geometry/projection.h"
#include "sfvo/geometry/stereo_camera.h"
#include "tests/support.h"

using sfvo::test::max_abs_diff;

TEST_CASE("disparity gives metric depth Z = fx * b / d with a validity mask", "[geometry][depth]") {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto disparity = torch::tensor({{{10.0, 0.5, 0.0}, {-3.0, inf, nan}}}, torch::kFloat64).requires_grad_(true);
  const auto fx = torch::tensor({700.0}, torch::kFloat64);
  const auto baseline = torch::tensor({0.54}, torch::kFloat64);
  const auto result = sfvo::disparity_to_depth(disparity, fx, baseline, 1.0);
  CHECK(result.depth[0][0][0].item<double>() == Approx(700.0 * 0.54 / 10.0));
  const std::vector<bool> expected_valid = {true, false, false, false, false, false};
  for (int i = 0; i < 6; ++i) CHECK(result.valid.view(-1)[i].item<bool>() == expected_valid[i]);
  CHECK(torch::isfinite(result.depth).all().item<bool>());
  const auto grad = torch::autograd::grad({result.depth.sum()}, {disparity})[0];
  CHECK(torch::isfinite(grad).all().item<bool>());
  CHECK(grad[0][0][0].item<double>() == Approx(-700.0 * 0.54 / 100.0));
  CHECK(grad[0][1][1].item<double>() == 0.0);
}

TEST_CASE("back-projection and projection are inverse for points in front", "[geometry][projection]") {
  torch::manual_seed(5);
  const auto depth = 1.0 + 50.0 * torch::rand({2, 6, 8}, torch::kFloat64);
  const auto K = torch::tensor({{90.0, 95.0, 3.7, 2.4}, {50.0, 50.0, 4.0, 3.0}}, torch::kFloat64);
  const auto X = sfvo::back_project(depth, K);
  CHECK(max_abs_diff(X.select(3, 2), depth) < 1e-12);
  const auto projection = sfvo::project(X.view({2, 48, 3}), K);
  const auto grid = sfvo::pixel_grid(6, 8, torch::kFloat64).view({1, 48, 2}).expand({2, 48, 2});
  CHECK(max_abs_diff(projection.pixels, grid) < 1e-9);
  CHECK(projection.in_front.all().item<bool>());
  const auto behind = sfvo::project(torch::tensor({{{1.0, 2.0, -3.0}}}, torch::kFloat64), K.narrow(0, 0, 1));
  CHECK_FALSE(behind.in_front.item<bool>());
  CHECK(torch::isfinite(behind.pixels).all().item<bool>());
}

TEST_CASE("bearing vectors are unit and point through their pixels", "[geometry][projection]") {
  const auto K = torch::tensor({{500.0, 500.0, 320.0, 240.0}}, torch::kFloat64);
  const auto pixels = torch::tensor({{{320.0, 240.0}, {820.0, 240.0}, {0.0, 0.0}}}, torch::kFloat64);
  const auto b = sfvo::bearing_vectors(pixels, K);
  CHECK(max_abs_diff(b.norm(2, -1), torch::ones({1, 3}, torch::kFloat64)) < 1e-15);
  CHECK(max_abs_diff(b[0][0], torch::tensor({0.0, 0.0, 1.0}, torch::kFloat64)) < 1e-15);
  CHECK(b[0][1][0].item<double>() == Approx(std::sqrt(0.5)));  // 45 degrees to the right
}

TEST_CASE("scaling a stereo camera to 1/8 keeps pixel centres and the baseline", "[geometry][camera]") {
  sfvo::StereoCamera kitti{718.856, 718.856, 607.1928, 185.2157, 0.5371657};
  const auto eighth = kitti.scaled(1.0 / 8, 1.0 / 8);
  CHECK(eighth.fx == Approx(718.856 / 8));
  CHECK(eighth.cx == Approx((607.1928 + 0.5) / 8 - 0.5));
  CHECK(eighth.baseline_m == kitti.baseline_m);
  // The full-resolution pixel centre cx maps to 1/8 coordinates consistently both ways.
  const auto back = eighth.scaled(8.0, 8.0);
  CHECK(back.cx == Approx(kitti.cx));
  CHECK(kitti.cropped(10, 20).cy == Approx(165.2157));
  sfvo::StereoCamera broken{0.0, 1.0, 0.0, 0.0, 0.5};
  CHECK_THROWS_WITH(broken.validate(), Catch::Contains("StereoCamera.fx"));
}
