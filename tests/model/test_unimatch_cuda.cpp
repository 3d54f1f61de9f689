// The CUDA paths (fused attention on LibTorch >= 2.0, autocast) against the official outputs and the
// CPU reference. Inputs are the fixture's real images: on random noise the correlation softmax is
// nearly flat, and operation order alone moves its expectation by more than any stated tolerance.
#include <ATen/Context.h>
#include <catch2/catch.hpp>

#include "sfvo/checkpoint/load_into.h"
#include "sfvo/checkpoint/state_dict.h"
#include "sfvo/core/npy.h"
#include "sfvo/core/torch_compat.h"
#include "sfvo/model/unimatch/attention.h"
#include "sfvo/model/unimatch/unimatch.h"
#include "tests/support.h"

namespace {

using sfvo::test::unimatch_fixture;

// CUDA runs other float32 kernels (cuDNN convolutions, fused attention) in another order than the
// CPU. The fixture README: outputs move by about 5e-3 px when an input is scaled by 1 + 1e-5, so
// operation order alone stays far below 1e-2 px. Measured on the H100 (session 5, TF32 off):
// 1.21e-3 (flow, propagated, against the official outputs) and 1.12e-3 (flow, matching, against
// the CPU). The CPU parity test keeps its 1e-3; a wrong layer moves these by whole pixels.
constexpr double kCudaEighthTolerance = 3e-3;

sfvo::unimatch::UniMatch fixture_model(sfvo::unimatch::Task task, const torch::Device& device) {
  sfvo::unimatch::UniMatchOptions options;
  options.task = task;
  sfvo::unimatch::UniMatch model(options);
  const auto path = unimatch_fixture(sfvo::unimatch::to_string(task), "checkpoint.pth");
  sfvo::checkpoint::load_into(*model, sfvo::checkpoint::load_state_dict(path), path);
  model->eval();
  model->to(device);
  return model;
}

// The fixture's images [1, 3, H, W] in 0..255, resized to h x w, as the model of `task` takes them.
std::pair<torch::Tensor, torch::Tensor> model_inputs(sfvo::unimatch::Task task, int64_t h, int64_t w) {
  const auto name = sfvo::unimatch::to_string(task);
  auto prepare = [&](const std::string& file) {
    auto image = sfvo::read_npy(unimatch_fixture(name, file)).to(torch::kFloat32);
    if (image.size(2) != h || image.size(3) != w) {
      image = torch::nn::functional::interpolate(
          image, torch::nn::functional::InterpolateFuncOptions().size(std::vector<int64_t>{h, w}).mode(torch::kBilinear).align_corners(false));
    }
    return task == sfvo::unimatch::Task::kStereo ? sfvo::unimatch::normalize_imagenet(image) : image;
  };
  return {prepare("image0.npy"), prepare("image1.npy")};
}

sfvo::unimatch::MatchRequest request_for(sfvo::unimatch::Task task) {
  sfvo::unimatch::MatchRequest request;
  request.bidirectional = task == sfvo::unimatch::Task::kFlow;
  return request;
}

// max |CUDA - official| of the fixture's outputs at 1/8 (matching, propagated) and at full resolution.
struct OfficialErrors {
  double matching, propagated, full;
};

OfficialErrors errors_against_official(sfvo::unimatch::Task task, const torch::Device& cuda) {
  const auto name = sfvo::unimatch::to_string(task);
  auto model = fixture_model(task, cuda);
  const auto a = sfvo::read_npy(unimatch_fixture(name, "model_input0.npy")).to(torch::kFloat32);
  const auto b = sfvo::read_npy(unimatch_fixture(name, "model_input1.npy")).to(torch::kFloat32);
  const auto out = model->forward(a.to(cuda), b.to(cuda), request_for(task));
  const auto full_res = task == sfvo::unimatch::Task::kStereo ? out.full_res.squeeze(1) : out.full_res;
  return {sfvo::test::max_abs_diff(out.matching, sfvo::read_npy(unimatch_fixture(name, "matching_1_8.npy"))),
          sfvo::test::max_abs_diff(out.propagated, sfvo::read_npy(unimatch_fixture(name, "propagated_1_8.npy"))),
          sfvo::test::max_abs_diff(full_res, sfvo::read_npy(unimatch_fixture(name, "final_full_res.npy")))};
}

}  // namespace

TEST_CASE("on CUDA the model reproduces the official outputs of both tasks", "[model][unimatch][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  at::globalContext().setAllowTF32CuDNN(false);
  at::globalContext().setAllowTF32CuBLAS(false);
  torch::NoGradGuard no_grad;
  const torch::Device cuda(torch::kCUDA, 0);
  for (const auto task : {sfvo::unimatch::Task::kFlow, sfvo::unimatch::Task::kStereo}) {
    CAPTURE(sfvo::unimatch::to_string(task));
    const auto [matching, propagated, full] = errors_against_official(task, cuda);
    INFO("max |CUDA - official|: matching " << matching << ", propagated " << propagated << ", full " << full);
    CHECK(matching < kCudaEighthTolerance);
    CHECK(propagated < kCudaEighthTolerance);
    CHECK(full < 1e-2);
  }
}

TEST_CASE("the CUDA model matches the CPU model at a larger size, and bf16 stays finite", "[model][unimatch][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  at::globalContext().setAllowTF32CuDNN(false);
  at::globalContext().setAllowTF32CuBLAS(false);
  torch::NoGradGuard no_grad;
  const torch::Device cuda(torch::kCUDA, 0);
  for (const auto task : {sfvo::unimatch::Task::kFlow, sfvo::unimatch::Task::kStereo}) {
    CAPTURE(sfvo::unimatch::to_string(task));
    const auto [a, b] = model_inputs(task, 96, 160);
    auto cpu_model = fixture_model(task, torch::kCPU);
    auto cuda_model = fixture_model(task, cuda);
    const auto ref = cpu_model->forward(a, b, request_for(task));
    const auto out = cuda_model->forward(a.to(cuda), b.to(cuda), request_for(task));
    const double feature = sfvo::test::max_abs_diff(out.feature0, ref.feature0);
    const double matching = sfvo::test::max_abs_diff(out.matching, ref.matching);
    const double propagated = sfvo::test::max_abs_diff(out.propagated, ref.propagated);
    const double full = sfvo::test::max_abs_diff(out.full_res, ref.full_res);
    INFO("max |CUDA - CPU|: features " << feature << ", matching " << matching << ", propagated " << propagated
                                       << ", full " << full);
    CHECK(feature < 1e-3);
    CHECK(matching < kCudaEighthTolerance);
    CHECK(propagated < kCudaEighthTolerance);
    CHECK(full < 1e-2);
    sfvo::compat::CudaAutocastGuard autocast(torch::kBFloat16);
    const auto low = cuda_model->forward(a.to(cuda), b.to(cuda), request_for(task));
    CHECK(torch::isfinite(low.full_res).all().item<bool>());
    CHECK(low.propagated.scalar_type() == torch::kFloat32);  // coordinates stay float32
    WARN("bf16 autocast: max |1/8 output - fp32| = " << sfvo::test::max_abs_diff(low.propagated, ref.propagated));
  }
}

TEST_CASE("with TF32 allowed, float32 attention on CUDA runs in float16, within TF32's error", "[model][attention][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  torch::NoGradGuard no_grad;
  torch::manual_seed(3);
  const auto options = torch::TensorOptions().device(torch::kCUDA, 0);
  // Two windows of 600 tokens of width 32, unit-scale as after a layer norm and a projection.
  const auto q = torch::randn({4, 600, 32}, options), k = torch::randn({4, 600, 32}, options),
             v = torch::randn({4, 600, 32}, options);
  const auto mask = torch::where(torch::rand({2, 600, 600}, options) < 0.5, torch::zeros({}, options),
                                 torch::full({}, -100.0, options));
  for (const bool masked : {false, true}) {
    CAPTURE(masked);
    const auto m = masked ? mask : torch::Tensor();
    const auto f64 = [](const torch::Tensor& t) { return t.defined() ? t.to(torch::kFloat64) : t; };
    const auto expected = sfvo::unimatch::blockwise_attention(f64(q), f64(k), f64(v), f64(m), int64_t{1} << 40);
    at::globalContext().setAllowTF32CuBLAS(false);
    CHECK_FALSE(sfvo::unimatch::attention_in_half_under_tf32(q, k, v));
    const auto strict = sfvo::unimatch::single_head_attention(q, k, v, m);
    at::globalContext().setAllowTF32CuBLAS(true);
    REQUIRE(sfvo::unimatch::attention_in_half_under_tf32(q, k, v));
    const auto tf32 = sfvo::unimatch::single_head_attention(q, k, v, m);
    const auto half = sfvo::unimatch::single_head_attention(q.to(torch::kHalf), k.to(torch::kHalf), v.to(torch::kHalf), m);
    at::globalContext().setAllowTF32CuBLAS(false);
    const double strict_error = sfvo::test::max_abs_diff(strict, expected);
    const double tf32_error = sfvo::test::max_abs_diff(tf32, expected);
    INFO("max |error| against float64: strict " << strict_error << ", TF32 " << tf32_error);
    CHECK(tf32.scalar_type() == torch::kFloat32);
    CHECK(torch::equal(tf32, half.to(torch::kFloat32)));  // the float16 kernels did the work
    CHECK(strict_error < 1e-5);
    // Float16 inputs round by 2^-11 relative; TF32 products' error on these shapes is about 2e-4.
    CHECK(tf32_error < 2e-3);
  }
}

TEST_CASE("attention keeps float32 where a gradient is needed, even with TF32 allowed", "[model][attention][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  const auto options = torch::TensorOptions().device(torch::kCUDA, 0);
  const auto q = torch::randn({2, 64, 32}, options).requires_grad_(), k = torch::randn({2, 64, 32}, options),
             v = torch::randn({2, 64, 32}, options);
  at::globalContext().setAllowTF32CuBLAS(true);
  CHECK_FALSE(sfvo::unimatch::attention_in_half_under_tf32(q, k, v));
  {
    torch::NoGradGuard no_grad;
    CHECK(sfvo::unimatch::attention_in_half_under_tf32(q, k, v));
  }
  at::globalContext().setAllowTF32CuBLAS(false);
}

TEST_CASE("with TF32 on (how sfvo_infer runs on CUDA) the model stays near the official outputs", "[model][unimatch][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  at::globalContext().setAllowTF32CuDNN(true);
  at::globalContext().setAllowTF32CuBLAS(true);
  torch::NoGradGuard no_grad;
  const torch::Device cuda(torch::kCUDA, 0);
  for (const auto task : {sfvo::unimatch::Task::kFlow, sfvo::unimatch::Task::kStereo}) {
    CAPTURE(sfvo::unimatch::to_string(task));
    const double propagated = errors_against_official(task, cuda).propagated;
    WARN("TF32 (products, convolutions, float16 attention): max |1/8 output - official| = " << propagated);
    // Measured on an H100 (session 23): 0.26 px (flow) and 0.15 px (stereo) at 1/8, the first
    // run of this test; its guessed bound of 0.03 px had never run. The fixture's weights come from
    // random initialisation, so its matching probabilities are flat and a small change in the
    // features moves the expected coordinate far; bf16 autocast moves the same outputs 4.4-5.1 px
    // (the test above), and a wrong layer whole pixels.
    CHECK(propagated < 0.5);
  }
  at::globalContext().setAllowTF32CuDNN(false);
  at::globalContext().setAllowTF32CuBLAS(false);
}
