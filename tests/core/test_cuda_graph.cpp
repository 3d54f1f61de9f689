#include <catch2/catch.hpp>

#include <stdexcept>

#include "sfvo/core/cuda_graph.h"
#include "sfvo/core/cuda_memory.h"
#include "tests/support.h"

namespace {

// Enough kernels (a product, an activation, reductions) that a replay of stale buffers would
// show: every output depends on both inputs.
std::vector<torch::Tensor> products(const std::vector<torch::Tensor>& in) {
  const auto p = torch::relu(torch::matmul(in[0], in[1])) + 1.0;  // [N, N]
  return {p, p.sum(0) * in[0].mean()};
}

}  // namespace

TEST_CASE("a graphed function wants a CUDA device and inputs on it", "[core][cuda_graph]") {
  CHECK_THROWS_WITH(sfvo::GraphedFunction(products, torch::kCPU), Catch::Contains("expected a CUDA device"));
  CHECK_THROWS_WITH(sfvo::GraphedFunction({}, torch::Device(torch::kCUDA, 0)), Catch::Contains("empty"));
  CHECK_THROWS_WITH(sfvo::GraphedFunction(products, torch::Device(torch::kCUDA, 0), 0), Catch::Contains("warmup_runs"));
  sfvo::GraphedFunction graphed(products, torch::Device(torch::kCUDA, 0));
  CHECK_THROWS_WITH(graphed({torch::ones({2, 2}), torch::ones({2, 2})}), Catch::Contains("input 0") && Catch::Contains("cpu"));
}

TEST_CASE("a graphed function replays the function on each call's inputs, and its outputs outlive the call",
          "[core][cuda_graph][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  REQUIRE(sfvo::cuda_graphs_available());
  torch::NoGradGuard no_grad;
  torch::manual_seed(5);
  const auto options = torch::TensorOptions().device(torch::kCUDA, 0);
  sfvo::GraphedFunction graphed(products, torch::Device(torch::kCUDA, 0));
  std::vector<std::vector<torch::Tensor>> inputs;
  for (int k = 0; k < 3; ++k) inputs.push_back({torch::randn({64, 64}, options), torch::randn({64, 64}, options)});
  const auto first = graphed(inputs[0]);
  for (const auto& in : inputs) {
    const auto got = graphed(in);
    const auto expected = products(in);
    REQUIRE(got.size() == 2);
    CHECK(torch::allclose(got[0], expected[0], 1e-5, 1e-5));
    CHECK(torch::allclose(got[1], expected[1], 1e-4, 1e-4));
  }
  // Clones, not the graph's buffers: later replays leave the first call's result alone.
  CHECK(torch::allclose(first[0], products(inputs[0])[0], 1e-5, 1e-5));
  CHECK(graphed.captures() == 1);
  // Another size captures again.
  const auto other = graphed({torch::randn({32, 32}, options), torch::randn({32, 32}, options)});
  CHECK(other[0].sizes() == torch::IntArrayRef({32, 32}));
  CHECK(graphed.captures() == 2);
}

TEST_CASE("a function that synchronises with the host fails to capture with CUDA's reason, and CUDA stays usable",
          "[core][cuda_graph][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  torch::NoGradGuard no_grad;
  const auto options = torch::TensorOptions().device(torch::kCUDA, 0);
  sfvo::GraphedFunction syncing(
      [](const std::vector<torch::Tensor>& in) {
        return std::vector<torch::Tensor>{in[0] * in[0].max().item<float>()};  // a device-to-host read
      },
      torch::Device(torch::kCUDA, 0));
  CHECK_THROWS_WITH(syncing({torch::ones({4}, options)}), Catch::Contains("capture failed"));
  // The failed capture left no stream in capture mode: ordinary work and a new graph still run.
  CHECK(torch::ones({4}, options).sum().item<float>() == 4.0f);
  sfvo::GraphedFunction graphed(products, torch::Device(torch::kCUDA, 0));
  const auto in = std::vector<torch::Tensor>{torch::randn({8, 8}, options), torch::randn({8, 8}, options)};
  CHECK(torch::allclose(graphed(in)[0], products(in)[0], 1e-5, 1e-5));
  // Nor did it leave the caching allocator capturing: with a capture registered there, LibTorch 2.11
  // hands no cached memory back (its emptyCache skips the default pool), so a freed 256 MiB block
  // would stay reserved for the rest of the process.
  const torch::Device cuda(torch::kCUDA, 0);
  sfvo::reset_cuda_memory_peaks(cuda);
  const double reserved_before = sfvo::cuda_memory_peaks(cuda).reserved_mib;
  { const auto block = torch::empty({64 << 20}, options.dtype(torch::kFloat32)); }
  sfvo::reset_cuda_memory_peaks(cuda);
  CHECK(sfvo::cuda_memory_peaks(cuda).reserved_mib < reserved_before + 255.0);
}
