// The CUDA paths (fused attention on LibTorch >= 2.0, autocast) against the CPU reference.
#include <catch2/catch.hpp>

#include "sfvo/checkpoint/load_into.h"
#include "sfvo/checkpoint/state_dict.h"
#include "sfvo/core/npy.h"
#include "sfvo/core/torch_compat.h"
#include "sfvo/model/unimatch/unimatch.h"
#include "tests/support.h"

namespace {

sfvo::unimatch::UniMatch fixture_model(sfvo::unimatch::Task task, const torch::Device& device) {
  sfvo::unimatch::UniMatchOptions options;
  options.task = task;
  sfvo::unimatch::UniMatch model(options);
  const auto path = sfvo::test::shared_path("fixtures/unimatch/" + sfvo::unimatch::to_string(task) + "/checkpoint.pth");
  sfvo::checkpoint::load_into(*model, sfvo::checkpoint::load_state_dict(path), path);
  model->eval();
  model->to(device);
  return model;
}

}  // namespace

TEST_CASE("the CUDA model matches the CPU model on both tasks", "[model][unimatch][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  at::globalContext().setAllowTF32CuDNN(false);
  at::globalContext().setAllowTF32CuBLAS(false);
  torch::NoGradGuard no_grad;
  const torch::Device cuda(torch::kCUDA, 0);
  for (const auto task : {sfvo::unimatch::Task::kFlow, sfvo::unimatch::Task::kStereo}) {
    for (auto [h, w] : std::vector<std::pair<int64_t, int64_t>>{{64, 96}, {96, 160}}) {
      CAPTURE(sfvo::unimatch::to_string(task), h, w);
      torch::manual_seed(5);
      auto a = torch::rand({1, 3, h, w}) * 255, b = torch::rand({1, 3, h, w}) * 255;
      if (task == sfvo::unimatch::Task::kStereo) {
        a = sfvo::unimatch::normalize_imagenet(a);
        b = sfvo::unimatch::normalize_imagenet(b);
      }
      sfvo::unimatch::MatchRequest request;
      request.bidirectional = task == sfvo::unimatch::Task::kFlow;
      auto cpu_model = fixture_model(task, torch::kCPU);
      auto cuda_model = fixture_model(task, cuda);
      const auto ref = cpu_model->forward(a, b, request);
      const auto out = cuda_model->forward(a.to(cuda), b.to(cuda), request);
      CHECK(sfvo::test::max_abs_diff(out.feature0, ref.feature0) < 1e-3);
      CHECK(sfvo::test::max_abs_diff(out.matching, ref.matching) < 1e-3);
      CHECK(sfvo::test::max_abs_diff(out.propagated, ref.propagated) < 1e-3);
      CHECK(sfvo::test::max_abs_diff(out.full_res, ref.full_res) < 1e-2);
      {
        sfvo::compat::CudaAutocastGuard autocast(torch::kBFloat16);
        const auto low = cuda_model->forward(a.to(cuda), b.to(cuda), request);
        CHECK(torch::isfinite(low.full_res).all().item<bool>());
        CHECK(low.propagated.scalar_type() == torch::kFloat32);  // coordinates stay float32
        WARN("bf16 autocast: max |1/8 output - fp32| = " << sfvo::test::max_abs_diff(low.propagated, ref.propagated));
      }
    }
  }
}
