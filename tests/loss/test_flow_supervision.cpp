// The supervised correspondence terms of the synthetic pretraining stage.
#include <catch2/catch.hpp>

#include <limits>

#include "sfvo/loss/flow_supervision.h"

using namespace sfvo::loss;

TEST_CASE("reduce_field averages each block's valid values in pixels of the reduced grid", "[loss][epe]") {
  auto field = torch::full({1, 2, 16, 16}, 16.0f);
  auto valid = torch::ones({1, 1, 16, 16}, torch::kBool);
  // Top-left 8x8 block: half of it holds 32 px, a quarter is invalid, one value is NaN.
  field.slice(2, 0, 4).slice(3, 0, 8).fill_(32.0f);
  valid.slice(2, 6, 8).slice(3, 0, 8).fill_(false);
  field[0][0][5][5] = std::numeric_limits<float>::quiet_NaN();
  // Bottom-right block: three quarters invalid.
  valid.slice(2, 8, 14).slice(3, 8, 16).fill_(false);
  const auto r = reduce_field(field, valid, 8);
  REQUIRE(r.values.sizes() == torch::IntArrayRef({1, 2, 2, 2}));
  // Valid pixels of block (0, 0): 32 of value 32, 15 of value 16 (48 - 1 NaN), for channel 0.
  CHECK(r.values[0][0][0][0].item<double>() == Approx((32.0 * 32 + 15 * 16.0) / 47 / 8));
  CHECK(r.values[0][1][0][0].item<double>() == Approx((32.0 * 32 + 15 * 16.0) / 47 / 8));  // NaN pixel dropped in both
  CHECK(r.values[0][0][0][1].item<double>() == Approx(2.0));
  CHECK(r.valid[0][0][0][0].item<bool>());
  CHECK_FALSE(r.valid[0][0][1][1].item<bool>());
  CHECK(r.values[0][0][1][1].item<double>() == 0.0);
  CHECK_THROWS_WITH(reduce_field(torch::zeros({1, 2, 12, 16}), torch::ones({1, 1, 12, 16}), 8), Catch::Contains("multiples of 8"));
}

TEST_CASE("end_point_error is the mean Euclidean error over valid pixels with finite gradients", "[loss][epe]") {
  auto prediction = torch::zeros({1, 2, 1, 3});
  prediction[0][0][0][0] = 3.0f;
  prediction[0][1][0][0] = 4.0f;                  // error 5
  prediction[0][0][0][2] = 100.0f;                // masked out
  prediction.requires_grad_(true);
  const auto target = torch::zeros({1, 2, 1, 3});  // pixel 1: exact match, error 0
  auto valid = torch::tensor({1.0f, 1.0f, 0.0f}).view({1, 1, 1, 3});
  const auto epe = end_point_error(prediction, target, valid);
  CHECK(epe.item<double>() == Approx(2.5).epsilon(1e-6));
  epe.backward();
  CHECK(torch::isfinite(prediction.grad()).all().item<bool>());
  CHECK(prediction.grad()[0][0][0][0].item<double>() == Approx(0.5 * 3.0 / 5.0).epsilon(1e-5));
  CHECK(prediction.grad()[0][0][0][2].item<double>() == 0.0);
  CHECK(end_point_error(prediction, target, torch::zeros({1, 1, 1, 3})).item<double>() == 0.0);
}

TEST_CASE("gain_shortfall is |1 - gain| per sample, blind to error across the field, with a safe still sample",
          "[loss][epe]") {
  torch::manual_seed(5);
  const auto target = torch::randn({3, 2, 4, 6});
  // Sample 0 carries 0.5 of its target, plus an error at right angles in every cell; sample 1 is
  // 1.5 times too long; sample 2's target does not move, and is left out.
  auto t = target.clone();
  t[2].zero_();
  const auto across = torch::stack({-t.select(1, 1), t.select(1, 0)}, 1);
  auto prediction = torch::stack({0.5 * t[0] + 0.7 * across[0], 1.5 * t[1], torch::randn({2, 4, 6})}).requires_grad_(true);
  const auto valid = torch::ones({3, 1, 4, 6}, torch::kBool);
  const auto shortfall = gain_shortfall(prediction, t, valid);
  CHECK(shortfall.item<double>() == Approx((0.5 + 0.5) / 2).epsilon(1e-5));
  shortfall.backward();
  CHECK(torch::isfinite(prediction.grad()).all().item<bool>());
  CHECK(prediction.grad()[2].abs().max().item<double>() == 0.0);
  // Sample 0 is too short: descending the gradient lengthens it along its target.
  CHECK((prediction.grad()[0] * t[0]).sum().item<double>() < 0.0);
  CHECK((prediction.grad()[1] * t[1]).sum().item<double>() > 0.0);
  // The exact field has none; invalid cells and non-finite targets do not count.
  CHECK(gain_shortfall(t, t, valid).item<double>() == Approx(0.0).margin(1e-6));
  auto half_valid = valid.clone();
  half_valid.narrow(3, 3, 3).fill_(false);
  auto broken = t.clone();
  broken.narrow(3, 3, 3).fill_(std::numeric_limits<float>::quiet_NaN());
  auto left_only = (0.5 * t).clone();
  left_only.narrow(3, 3, 3).fill_(100.0f);
  CHECK(gain_shortfall(left_only.narrow(0, 0, 2), t.narrow(0, 0, 2), half_valid.narrow(0, 0, 2)).item<double>() ==
        Approx(0.5).epsilon(1e-5));
  CHECK(gain_shortfall(left_only.narrow(0, 0, 2), broken.narrow(0, 0, 2), valid.narrow(0, 0, 2)).item<double>() ==
        Approx(0.5).epsilon(1e-5));
  // Nothing moves: 0, with a graph to back-propagate through.
  const auto still = torch::randn({1, 2, 4, 6}).requires_grad_(true);
  const auto none = gain_shortfall(still, torch::zeros({1, 2, 4, 6}), torch::ones({1, 1, 4, 6}));
  CHECK(none.item<double>() == 0.0);
  none.backward();
  CHECK(still.grad().abs().max().item<double>() == 0.0);
}
