// The transformers' layer norm: the module's forward on the CPU and wherever gradients or a trace
// need it, the fused kernel for inference on CUDA, held to the module's result and dtype (float32
// under autocast, as autocast runs layer_norm).
#include <catch2/catch.hpp>

#include "sfvo/core/torch_compat.h"
#include "sfvo/model/unimatch/layer_norm.h"
#include "sfvo/model/unimatch/precision.h"
#include "tests/support.h"

namespace {

using sfvo::unimatch::layer_norm;

torch::nn::LayerNorm random_norm(int64_t size, const torch::Device& device) {
  torch::nn::LayerNorm norm(torch::nn::LayerNormOptions({size}));
  torch::NoGradGuard no_grad;
  norm->weight.copy_(1.0 + 0.5 * torch::randn({size}));
  norm->bias.copy_(0.3 * torch::randn({size}));
  norm->to(device);
  return norm;
}


}  // namespace

TEST_CASE("layer norm on the CPU is the module's forward", "[model][unimatch][layer_norm]") {
  torch::manual_seed(7);
  auto norm = random_norm(24, torch::kCPU);
  const auto x = 5.0 + torch::randn({3, 10, 24});
  CHECK_FALSE(sfvo::unimatch::layer_norm_uses_cuda_kernel(x, norm));
  const auto y = layer_norm(x, norm);
  CHECK(torch::equal(y, norm->forward(x)));
  // Each row normalised, then scaled and shifted: (y - bias) / weight has zero mean, unit variance.
  const auto unit = (y - norm->bias) / norm->weight;
  CHECK(unit.mean(-1).abs().max().item<double>() < 1e-5);
  CHECK((unit.var(-1, false) - 1.0).abs().max().item<double>() < 1e-3);
}

TEST_CASE("layer norm on CUDA: the fused kernel matches the module in float32 and under autocast",
          "[model][unimatch][layer_norm][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  const torch::NoGradGuard no_grad;
  const torch::Device cuda(torch::kCUDA);
  torch::manual_seed(8);
  // The transformers' 128 channels (2 x 4800 tokens at 480x640), and sizes that leave lanes empty.
  for (const int64_t size : {128, 3, 96, 200, 1024}) {
    INFO("size " << size);
    auto norm = random_norm(size, cuda);
    const auto x = (2.0 + 3.0 * torch::randn({2, size == 128 ? 4800 : 37, size})).to(cuda);
    REQUIRE(sfvo::unimatch::layer_norm_uses_cuda_kernel(x, norm));
    const auto y = layer_norm(x, norm);
    REQUIRE(y.scalar_type() == torch::kFloat32);
    CHECK(sfvo::test::max_abs_diff(y, norm->forward(x)) < 2e-5);
    for (const auto dtype : {torch::kBFloat16, torch::kFloat16}) {
      INFO(dtype);
      const auto x16 = x.to(dtype);
      {
        const sfvo::compat::CudaAutocastGuard autocast(dtype);
        REQUIRE(sfvo::compat::cuda_autocast_active());
        const auto fused = layer_norm(x16, norm);
        const auto expected = norm->forward(x16);  // autocast: float32, from the exact upcast
        REQUIRE(expected.scalar_type() == torch::kFloat32);
        REQUIRE(fused.scalar_type() == torch::kFloat32);
        CHECK(sfvo::test::max_abs_diff(fused, expected) < 2e-5);
        // With autocast excluded, ops keep their inputs' dtype: so does the kernel.
        const sfvo::unimatch::FullPrecisionScope full_precision;
        CHECK_FALSE(sfvo::compat::cuda_autocast_active());
        CHECK(layer_norm(x16, norm).scalar_type() == dtype);
      }
      // Outside autocast the output keeps the input's 16 bits: one rounding of the float32 result
      // (outputs within +-8 here: bf16 spacing 2^-4 at 8, fp16 2^-7).
      const auto kept = layer_norm(x16, norm);
      REQUIRE(kept.scalar_type() == dtype);
      CHECK(sfvo::test::max_abs_diff(kept, norm->forward(x16.to(torch::kFloat32))) < (dtype == torch::kBFloat16 ? 6.3e-2 : 8e-3));
    }
  }
}

TEST_CASE("layer norm on CUDA keeps the module's path where gradients or other parameters need it",
          "[model][unimatch][layer_norm][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  torch::manual_seed(9);
  const torch::Device cuda(torch::kCUDA);
  auto norm = random_norm(16, cuda);
  const auto x = torch::randn({4, 16}, torch::TensorOptions().device(cuda)).requires_grad_(true);
  CHECK_FALSE(sfvo::unimatch::layer_norm_uses_cuda_kernel(x, norm));  // weights and x want gradients
  layer_norm(x, norm).pow(2).sum().backward();
  REQUIRE(x.grad().defined());
  CHECK(norm->weight.grad().abs().sum().item<double>() > 0);
  const torch::NoGradGuard no_grad;
  CHECK(sfvo::unimatch::layer_norm_uses_cuda_kernel(x.detach(), norm));
  CHECK_FALSE(sfvo::unimatch::layer_norm_uses_cuda_kernel(torch::randn({16, 4}, x.options()).t(), norm));  // not contiguous
  auto wide = random_norm(2048, cuda);
  CHECK_FALSE(sfvo::unimatch::layer_norm_uses_cuda_kernel(torch::randn({2, 2048}, x.options()), wide));
}
