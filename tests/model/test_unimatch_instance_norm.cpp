// The backbone's instance norm: LibTorch's on the CPU and wherever gradients or a trace need it,
// the fused kernel for inference on CUDA. The kernel is held to LibTorch's result in float32
// (the reference computes its statistics in float32 too) and to one rounding in 16 bits.
#include <catch2/catch.hpp>

#include <limits>

#include "sfvo/model/unimatch/instance_norm.h"
#include "sfvo/model/unimatch/norm_operators.h"
#include "tests/support.h"

namespace {

namespace F = torch::nn::functional;

using sfvo::unimatch::instance_norm;

torch::Tensor reference(const torch::Tensor& x, bool relu) {
  auto y = F::instance_norm(x.to(torch::kFloat32), F::InstanceNormFuncOptions().eps(1e-5));
  return relu ? y.relu() : y;
}


}  // namespace

TEST_CASE("instance norm leaves every plane with zero mean and unit variance, then applies the ReLU",
          "[model][unimatch][instance_norm]") {
  torch::manual_seed(3);
  // A mean far from zero (activations after a biased convolution) and planes of different scale.
  const auto x = 40.0 + torch::randn({2, 3, 9, 11}) * torch::linspace(0.1, 5.0, 6).view({2, 3, 1, 1});
  const auto y = instance_norm(x, /*relu=*/false);
  REQUIRE(y.sizes() == x.sizes());
  const auto mean = y.mean({2, 3});
  const auto variance = y.var({2, 3}, /*unbiased=*/false);
  CHECK(mean.abs().max().item<double>() < 1e-5);
  // Biased variance plus eps 1e-5 in the denominator: var(y) = var / (var + 1e-5).
  const auto expected = x.var({2, 3}, false) / (x.var({2, 3}, false) + 1e-5);
  CHECK(sfvo::test::max_abs_diff(variance, expected) < 1e-5);
  const auto rectified = instance_norm(x, /*relu=*/true);
  CHECK(rectified.min().item<double>() == 0.0);
  CHECK(sfvo::test::max_abs_diff(rectified, y.clamp_min(0)) == 0.0);
}

TEST_CASE("instance norm on CUDA: the fused kernel matches LibTorch's in float32, float16 and bfloat16",
          "[model][unimatch][instance_norm][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  REQUIRE(sfvo::unimatch::norm_kernels_built());
  const torch::NoGradGuard no_grad;
  torch::manual_seed(5);
  // The backbone's 1/2 level at 480x640 (vectorised loads), its 1/8 level, and an odd plane
  // (element by element); a mean of 30 tests the shifted sums.
  for (const auto& shape : std::vector<std::vector<int64_t>>{{2, 64, 240, 320}, {2, 128, 60, 80}, {1, 3, 7, 9}}) {
    const auto x32 = (30.0 + 2.0 * torch::randn(shape)).cuda();
    for (const auto dtype : {torch::kFloat32, torch::kFloat16, torch::kBFloat16}) {
      const auto x = x32.to(dtype);
      REQUIRE(sfvo::unimatch::instance_norm_uses_cuda_kernel(x));
      for (const bool relu : {false, true}) {
        INFO("shape " << torch::IntArrayRef(shape) << ", " << dtype << ", relu " << relu);
        const auto y = instance_norm(x, relu);
        REQUIRE(y.scalar_type() == dtype);
        REQUIRE(y.sizes() == x.sizes());
        const auto expected = reference(x, relu);  // statistics of the same rounded input
        // Outputs are within +-4 or so: float32 agrees to rounding of the statistics; 16 bits to
        // one rounding of the result (fp16 spacing 2^-8 at 4, bf16 2^-5).
        const double bound = dtype == torch::kFloat32 ? 2e-5 : (dtype == torch::kFloat16 ? 4e-3 : 3.2e-2);
        CHECK(sfvo::test::max_abs_diff(y, expected) < bound);
        CHECK(std::isfinite(y.to(torch::kFloat32).sum().item<double>()));
      }
    }
  }
  // A constant plane normalises to zeros (variance 0, eps keeps it finite).
  const auto constant = torch::full({1, 2, 16, 16}, 7.0, torch::TensorOptions().device(torch::kCUDA));
  CHECK(instance_norm(constant, false).abs().max().item<double>() == 0.0);
  // A NaN poisons its own plane, as in LibTorch's layer and its ReLU, and no other.
  auto poisoned = torch::randn({1, 3, 16, 16}).cuda();
  poisoned[0][1][5][7].fill_(std::numeric_limits<float>::quiet_NaN());
  const auto nan_out = instance_norm(poisoned, /*relu=*/true).cpu();
  CHECK(torch::isnan(nan_out[0][1]).all().item<bool>());
  CHECK(torch::isfinite(nan_out[0][0]).all().item<bool>());
  CHECK(torch::isfinite(nan_out[0][2]).all().item<bool>());
  CHECK(torch::equal(torch::isnan(nan_out), torch::isnan(reference(poisoned, true).cpu())));
}

TEST_CASE("instance norm on CUDA keeps LibTorch's path where gradients or another layout need it",
          "[model][unimatch][instance_norm][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  torch::manual_seed(6);
  auto x = torch::randn({1, 4, 8, 8}, torch::TensorOptions().device(torch::kCUDA)).requires_grad_(true);
  CHECK_FALSE(sfvo::unimatch::instance_norm_uses_cuda_kernel(x));
  instance_norm(x, true).sum().backward();
  REQUIRE(x.grad().defined());
  CHECK(x.grad().abs().sum().item<double>() > 0);

  const torch::NoGradGuard no_grad;
  const auto channels_last = torch::randn({2, 8, 6, 10}).cuda().contiguous(torch::MemoryFormat::ChannelsLast);
  CHECK_FALSE(sfvo::unimatch::instance_norm_uses_cuda_kernel(channels_last));
  CHECK(sfvo::test::max_abs_diff(instance_norm(channels_last, true), reference(channels_last, true)) < 1e-5);
}
