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
