#include <catch2/catch.hpp>

#include "sfvo/loss/masked_mean.h"
#include "sfvo/loss/ssim.h"
#include "sfvo/loss/warp.h"
#include "tests/support.h"

using sfvo::loss::ssim;
using sfvo::loss::ssim_loss_map;

namespace {
using sfvo::test::kF64;
}

TEST_CASE("SSIM of an image with itself is 1 and its loss 0", "[loss][ssim]") {
  torch::manual_seed(0);
  const torch::Tensor x = torch::rand({2, 3, 10, 12}, kF64);
  CHECK(sfvo::test::max_abs_diff(ssim(x, x), torch::ones_like(x)) < 1e-12);
  CHECK(ssim_loss_map(x, x).abs().max().item<double>() < 1e-12);
}

TEST_CASE("SSIM of two constant images is (2ab + C1) / (a^2 + b^2 + C1)", "[loss][ssim]") {
  const torch::Tensor x = torch::full({1, 1, 6, 6}, 0.2, kF64);
  const torch::Tensor y = torch::full({1, 1, 6, 6}, 0.6, kF64);
  // By hand: (0.24 + 0.0001) / (0.04 + 0.36 + 0.0001) = 0.2401 / 0.4001; loss = (1 - that) / 2.
  const double expected_ssim = 0.2401 / 0.4001;
  CHECK(sfvo::test::max_abs_diff(ssim(x, y), torch::full_like(x, expected_ssim)) < 1e-12);
  CHECK(ssim_loss_map(x, y).mean().item<double>() == Approx(0.08 / 0.4001).epsilon(1e-12));
  CHECK(0.08 / 0.4001 == Approx(0.19995001));
}

TEST_CASE("SSIM of a centre spot against a flat image follows the formula with hand-computed moments",
          "[loss][ssim]") {
  // 3x3 images: the centre pixel's window is the whole image, no padding involved.
  const torch::Tensor x = torch::full({1, 1, 3, 3}, 0.5, kF64);
  torch::Tensor y = torch::zeros({1, 1, 3, 3}, kF64);
  y[0][0][1][1] = 1.0;
  const double C1 = 1e-4, C2 = 9e-4;
  const double mu_x = 0.5, mu_y = 1.0 / 9.0, var_x = 0.0, var_y = 1.0 / 9.0 - 1.0 / 81.0, cov = 0.0;
  const double expected = (2 * mu_x * mu_y + C1) * (2 * cov + C2) / ((mu_x * mu_x + mu_y * mu_y + C1) * (var_x + var_y + C2));
  CHECK(ssim(x, y)[0][0][1][1].item<double>() == Approx(expected).epsilon(1e-12));
  CHECK(expected == Approx(0.0038265).epsilon(1e-4));  // a spot hardly resembles a flat patch
}

TEST_CASE("warping by a constant integer flow shifts the image and masks what came from outside", "[loss][warp]") {
  const torch::Tensor image = torch::arange(20, kF64).view({1, 1, 4, 5});
  torch::Tensor flow = torch::zeros({1, 2, 4, 5}, kF64);
  flow.select(1, 0).fill_(1.0);  // sample one pixel to the right
  const auto right = sfvo::loss::warp_by_flow(image, flow);
  using torch::indexing::Slice;
  CHECK(sfvo::test::max_abs_diff(right.image.index({Slice(), Slice(), Slice(), Slice(0, 4)}),
                                 image.index({Slice(), Slice(), Slice(), Slice(1, 5)})) < 1e-12);
  CHECK(right.image.index({0, 0, Slice(), 4}).abs().sum().item<double>() == 0.0);
  CHECK(right.in_bounds.index({0, 0, Slice(), Slice(0, 4)}).min().item<double>() == 1.0);
  CHECK(right.in_bounds.index({0, 0, Slice(), 4}).max().item<double>() == 0.0);

  flow.zero_();
  flow.select(1, 1).fill_(-1.0);  // one pixel up: the first row comes from outside
  const auto up = sfvo::loss::warp_by_flow(image, flow);
  CHECK(sfvo::test::max_abs_diff(up.image.index({Slice(), Slice(), Slice(1, 4)}),
                                 image.index({Slice(), Slice(), Slice(0, 3)})) < 1e-12);
  CHECK(up.in_bounds.sum().item<double>() == 15.0);
  CHECK(up.in_bounds.index({0, 0, 0}).max().item<double>() == 0.0);
}

TEST_CASE("warping by half a pixel interpolates bilinearly", "[loss][warp]") {
  const torch::Tensor image = torch::arange(20, kF64).view({1, 1, 4, 5});
  torch::Tensor flow = torch::zeros({1, 2, 4, 5}, kF64);
  flow.select(1, 0).fill_(0.5);
  const auto warped = sfvo::loss::warp_by_flow(image, flow);
  CHECK(warped.image[0][0][2][1].item<double>() == Approx(11.5));
  CHECK(warped.in_bounds[0][0][2][4].item<double>() == 0.0);  // 4.5 lies beyond the last pixel centre
}

TEST_CASE("warping by disparity samples the right image at x - d", "[loss][warp]") {
  const torch::Tensor right = torch::arange(20, kF64).view({1, 1, 4, 5});
  const torch::Tensor disparity = torch::full({1, 1, 4, 5}, 2.0, kF64);
  const auto warped = sfvo::loss::warp_by_disparity(right, disparity);
  CHECK(warped.image[0][0][1][3].item<double>() == 6.0);  // right(1, 1)
  CHECK(warped.in_bounds.index({0, 0, torch::indexing::Slice(), torch::indexing::Slice(0, 2)}).max().item<double>() == 0.0);
  CHECK(warped.in_bounds.sum().item<double>() == 12.0);
}

TEST_CASE("a masked mean over an empty mask is 0 with a finite gradient, and ignores NaN outside the mask",
          "[loss][mask]") {
  torch::Tensor values = torch::tensor({1.0, 2.0, std::nan("")}, kF64).requires_grad_(true);
  const torch::Tensor mask = torch::tensor({1.0, 1.0, 0.0}, kF64);
  const torch::Tensor mean = sfvo::loss::masked_mean(values, mask);
  CHECK(mean.item<double>() == 1.5);
  const torch::Tensor empty = sfvo::loss::masked_mean(values, torch::zeros_like(mask));
  CHECK(empty.item<double>() == 0.0);
  (mean + empty).backward();
  CHECK(torch::isfinite(values.grad()).all().item<bool>());
  CHECK(values.grad()[0].item<double>() == 0.5);
}
