// The fused norms as TorchScript operators: what they compute (LibTorch's layers on the CPU, the
// kernels on CUDA) and that a trace records them only where asked.
#include <catch2/catch.hpp>

#include <torch/csrc/jit/frontend/tracer.h>
#include <torch/script.h>

#include <optional>

#include "sfvo/core/torch_compat.h"
#include "sfvo/model/unimatch/instance_norm.h"
#include "sfvo/model/unimatch/layer_norm.h"
#include "sfvo/model/unimatch/norm_operators.h"
#include "tests/support.h"

namespace {

using sfvo::unimatch::instance_norm_operator;
using sfvo::unimatch::layer_norm_operator;

// The nodes of a module's forward of one kind.
int count_nodes(torch::jit::Module& module, const char* kind) {
  int n = 0;
  for (const auto* node : module.get_method("forward").graph()->nodes()) {
    n += node->kind().toQualString() == std::string(kind) ? 1 : 0;
  }
  return n;
}

// x -> layer_norm(instance_norm(x)) through the model's own functions, traced as a module's forward.
torch::jit::Module trace_norms(const torch::Tensor& x, torch::nn::LayerNorm& norm) {
  torch::jit::Module module("Norms");
  auto state = torch::jit::tracer::trace(
                   {x},
                   [&](torch::jit::Stack s) -> torch::jit::Stack {
                     const auto y = sfvo::unimatch::instance_norm(s[0].toTensor(), /*relu=*/true);  // [B, C, H, W]
                     return {sfvo::unimatch::layer_norm(y, norm)};  // over W
                   },
                   [](const torch::autograd::Variable&) { return std::string(); }, /*strict=*/false,
                   /*force_outplace=*/false, &module, {"x"})
                   .first;
  module.type()->addMethod(module._ivalue()->compilation_unit()->create_function(
      c10::QualifiedName(*module.type()->name(), "forward"), state->graph));
  return module;
}

torch::nn::LayerNorm random_norm(int64_t size) {
  torch::nn::LayerNorm norm(torch::nn::LayerNormOptions({size}));
  torch::NoGradGuard no_grad;
  norm->weight.copy_(1.0 + 0.5 * torch::randn({size}));
  norm->bias.copy_(0.3 * torch::randn({size}));
  // A trace bakes them in as constants, which must not want gradients.
  for (auto& p : norm->parameters()) p.requires_grad_(false);
  return norm;
}

}  // namespace

TEST_CASE("the norm operators compute LibTorch's layers on the CPU", "[model][unimatch][norm_operators]") {
  sfvo::unimatch::register_norm_operators();
  torch::manual_seed(3);
  const auto x = 4.0 + 2.0 * torch::randn({2, 3, 5, 7});
  const auto reference = torch::nn::functional::instance_norm(x, torch::nn::functional::InstanceNormFuncOptions().eps(1e-5));
  CHECK(torch::allclose(instance_norm_operator(x, false), reference, 1e-6, 1e-6));
  CHECK(torch::allclose(instance_norm_operator(x, true), reference.relu(), 1e-6, 1e-6));
  auto norm = random_norm(7);
  torch::NoGradGuard no_grad;
  CHECK(torch::allclose(layer_norm_operator(x, norm->weight, norm->bias, 1e-5, false), norm->forward(x), 1e-6, 1e-6));
  // float_output: the bf16 input read as it is, the result float32 (what autocast makes of layer_norm).
  const auto half = x.to(torch::kBFloat16);
  const auto widened = layer_norm_operator(half, norm->weight, norm->bias, 1e-5, true);
  CHECK(widened.scalar_type() == torch::kFloat32);
  CHECK(torch::allclose(widened, norm->forward(half.to(torch::kFloat32)), 1e-6, 1e-6));
  CHECK_THROWS_WITH(layer_norm_operator(x, norm->weight.narrow(0, 0, 6), norm->bias, 1e-5, false),
                    Catch::Contains("sfvo::layer_norm") && Catch::Contains("[C]"));
  CHECK_THROWS_WITH(instance_norm_operator(x.flatten(2), false), Catch::Contains("sfvo::instance_norm"));
}

TEST_CASE("a trace records the norm operators only under NormOperatorsInTrace, and runs them",
          "[model][unimatch][norm_operators]") {
  torch::manual_seed(4);
  const auto x = 1.0 + torch::randn({1, 2, 4, 6});
  auto norm = random_norm(6);
  torch::NoGradGuard no_grad;
  auto plain = trace_norms(x, norm);
  CHECK(count_nodes(plain, "sfvo::instance_norm") == 0);
  CHECK(count_nodes(plain, "sfvo::layer_norm") == 0);
  std::optional<torch::jit::Module> with_operators;
  {
    sfvo::unimatch::NormOperatorsInTrace in_trace;
    CHECK(sfvo::unimatch::norm_operators_in_trace());
    with_operators = trace_norms(x, norm);
  }
  CHECK_FALSE(sfvo::unimatch::norm_operators_in_trace());
  CHECK(count_nodes(*with_operators, "sfvo::instance_norm") == 1);
  CHECK(count_nodes(*with_operators, "sfvo::layer_norm") == 1);
  // The traced graph runs the operators on new input, to LibTorch's result.
  const auto other = 3.0 * torch::randn({1, 2, 4, 6});
  const auto result = with_operators->forward({other}).toTensor();
  const auto expected =
      norm->forward(torch::nn::functional::instance_norm(other, torch::nn::functional::InstanceNormFuncOptions().eps(1e-5))
                        .relu());
  CHECK(torch::allclose(result, expected, 1e-5, 1e-5));
}

TEST_CASE("on CUDA the norm operators run the fused kernels", "[model][unimatch][norm_operators][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  torch::manual_seed(5);
  const torch::Device cuda(torch::kCUDA);
  const auto x = (2.0 + torch::randn({2, 16, 12, 20})).to(cuda);
  REQUIRE(sfvo::unimatch::instance_norm_kernel_takes(x));
  CHECK(torch::equal(instance_norm_operator(x, true), sfvo::unimatch::fused_instance_norm(x, true)));
  const auto reference = torch::nn::functional::instance_norm(x, torch::nn::functional::InstanceNormFuncOptions().eps(1e-5));
  CHECK(torch::allclose(instance_norm_operator(x, false), reference, 1e-4, 1e-4));
  auto norm = random_norm(20);
  norm->to(cuda);
  torch::NoGradGuard no_grad;
  const auto half = x.to(torch::kBFloat16);
  REQUIRE(sfvo::unimatch::layer_norm_kernel_takes(half, norm->weight, norm->bias));
  const auto y = layer_norm_operator(half, norm->weight, norm->bias, 1e-5, true);
  CHECK(y.scalar_type() == torch::kFloat32);
  CHECK(torch::equal(y, sfvo::unimatch::fused_layer_norm(half, norm->weight, norm->bias, 1e-5, true)));
  CHECK(torch::allclose(y, norm->forward(half.to(torch::kFloat32)), 1e-4, 1e-4));
}
