#include <catch2/catch.hpp>

#include <limits>

#include "sfvo/solver/fused_pnp.h"
#include "sfvo/solver/fused_pnp_core.h"
#include "sfvo/solver/procrustes.h"
#include "sfvo/solver/synthetic_problem.h"
#include "tests/support.h"

using namespace sfvo;
using namespace sfvo::test;

namespace {

PnpSolver solver_with(PnpImplementation implementation, int iterations = 20) {
  PnpOptions options;
  options.implementation = implementation;
  options.iterations = iterations;
  return PnpSolver(options);
}

PnpProblem converted(PnpProblem problem, const torch::Device& device, torch::Dtype dtype) {
  for (auto* c : {&problem.forward, &problem.backward}) {
    c->points = c->points.to(device, dtype);
    c->bearings = c->bearings.to(device, dtype);
    c->rotation_weights = c->rotation_weights.to(device, dtype);
    c->translation_weights = c->translation_weights.to(device, dtype);
    if (c->mask.defined()) c->mask = c->mask.to(device);
  }
  return problem;
}

// Noisy problems with outliers, half of them warm-started near the truth.
struct NoisyProblems {
  PnpProblem problem;
  torch::Tensor R_init, t_init;
};

NoisyProblems noisy_problems(int64_t batch, int64_t points, uint64_t seed) {
  torch::manual_seed(seed);
  SyntheticSpec spec;
  spec.batch = batch;
  spec.points = points;
  auto data = make_problem(spec);
  add_observation_noise(data.problem, 0.5, 0.3, 500.0);
  const auto warm = torch::arange(batch) % 2 == 0;  // [B]
  const auto nudge = random_rotations(batch, 1.0, torch::kFloat64);
  auto R_init = torch::where(warm.view({batch, 1, 1}), torch::bmm(nudge, data.R_true), torch::eye(3, torch::kFloat64).expand({batch, 3, 3}));
  auto t_init = torch::where(warm.view({batch, 1}), data.t_true + 0.05, torch::zeros_like(data.t_true));
  return {data.problem, R_init, t_init};
}

// A batch of one healthy problem and the degenerate cases of the degenerate-input tests.
PnpProblem mixed_batch(torch::Tensor* R_init) {
  torch::manual_seed(41);
  SyntheticSpec spec;
  spec.batch = 7;
  spec.points = 50;
  auto data = make_problem(spec);
  auto& f = data.problem.forward;
  auto& b = data.problem.backward;
  for (auto* c : {&f, &b}) {
    c->rotation_weights = c->rotation_weights.clone();
    c->translation_weights = c->translation_weights.clone();
    c->points = c->points.clone();
    c->bearings = c->bearings.clone();
    c->mask = torch::ones(c->rotation_weights.sizes(), torch::kBool);
  }
  // 1: all weights zero.
  for (auto* c : {&f, &b}) {
    c->rotation_weights[1].zero_();
    c->translation_weights[1].zero_();
  }
  // 2: two correspondences in all.
  for (auto* c : {&f, &b}) {
    c->rotation_weights[2].narrow(0, 1, 49).zero_();
    c->translation_weights[2].narrow(0, 1, 49).zero_();
  }
  // 3: half the points NaN, some bearings infinite, some points beyond the overflow guard.
  f.points[3].narrow(0, 0, 25).fill_(std::numeric_limits<double>::quiet_NaN());
  b.bearings[3].narrow(0, 0, 10).fill_(std::numeric_limits<double>::infinity());
  b.points[3].narrow(0, 10, 5).fill_(1e9);
  // 4: everything masked out.
  f.mask[4].fill_(false);
  b.mask[4].fill_(false);
  // 5: a non-finite warm start (falls back to identity), otherwise healthy.
  // 6: all points on one ray through the camera centre (translation along it unobservable).
  for (auto* c : {&f, &b}) {
    const auto depth = torch::linspace(2.0, 40.0, 50, torch::kFloat64).unsqueeze(1);
    c->points[6].copy_(depth * torch::tensor({0.1, -0.05, 1.0}, torch::kFloat64));
    c->bearings[6].copy_(torch::tensor({0.1, -0.05, 1.0}, torch::kFloat64).expand({50, 3}) / std::sqrt(1.0125));
  }
  *R_init = torch::eye(3, torch::kFloat64).repeat({7, 1, 1});
  (*R_init)[5].fill_(std::numeric_limits<double>::quiet_NaN());
  return data.problem;
}

}  // namespace

TEST_CASE("the fused Wahba rotation equals the SVD's, repeated singular values included", "[solver][fused]") {
  torch::manual_seed(3);
  auto H = torch::randn({64, 3, 3}, torch::kFloat64);
  // Rank 2, repeated singular values and a reflection-nearest case among them.
  H[0] = torch::mm(random_rotations(1, 90, torch::kFloat64)[0], torch::diag(torch::tensor({2.0, 1.0, 0.0}, torch::kFloat64)));
  H[1] = random_rotations(1, 170, torch::kFloat64)[0] * 3.0;
  H[2] = torch::mm(random_rotations(1, 90, torch::kFloat64)[0], torch::diag(torch::tensor({1.0, 1.0, -0.5}, torch::kFloat64)));
  const auto reference = procrustes_rotation(H);
  const auto H_rows = H.contiguous();
  double worst_rotation = 0, worst_singular = 0;
  for (int64_t i = 0; i < H.size(0); ++i) {
    double R[9], s[3];
    fused::wahba_rotation(H_rows[i].data_ptr<double>(), R);
    fused::singular_values(H_rows[i].data_ptr<double>(), s);
    const auto R_fused = torch::from_blob(R, {3, 3}, torch::kFloat64).clone();
    const auto s_fused = torch::from_blob(s, {3}, torch::kFloat64).clone();
    worst_rotation = std::max(worst_rotation, max_abs_diff(R_fused, reference.R[i]));
    worst_singular = std::max(worst_singular, max_abs_diff(s_fused, reference.singular_values[i]));
  }
  INFO("largest entry difference of R " << worst_rotation << ", of the singular values " << worst_singular);
  CHECK(worst_rotation < 1e-12);
  CHECK(worst_singular < 1e-12);
}

TEST_CASE("the fused host solve matches the tensor solver on noisy problems with warm starts", "[solver][fused]") {
  const auto data = noisy_problems(6, 400, 17);
  auto tensor = solver_with(PnpImplementation::kTensor);
  auto fused = solver_with(PnpImplementation::kFused);
  torch::NoGradGuard no_grad;
  SECTION("float64") {
    REQUIRE(fused->use_fused_solve(data.problem, data.R_init, data.t_init));
    const auto expected = tensor->forward(data.problem, data.R_init, data.t_init);
    const auto got = fused->forward(data.problem, data.R_init, data.t_init);
    CHECK(max_abs_diff(expected.R_next_cur, got.R_next_cur) < 1e-10);
    CHECK(max_abs_diff(expected.t_next_cur, got.t_next_cur) < 1e-9);
    CHECK(torch::equal(expected.valid, got.valid));
    CHECK(got.valid.all().item<bool>());
  }
  SECTION("float32") {
    const auto problem = converted(data.problem, torch::kCPU, torch::kFloat32);
    const auto R_init = data.R_init.to(torch::kFloat32), t_init = data.t_init.to(torch::kFloat32);
    const auto reference = tensor->forward(data.problem, data.R_init, data.t_init);  // float64
    const auto expected = tensor->forward(problem, R_init, t_init);
    const auto got = fused->forward(problem, R_init, t_init);
    // The fused solve sums in float64, so it is nearer the float64 answer than float32 tensor ops.
    const double fused_error = max_abs_diff(got.t_next_cur, reference.t_next_cur);
    const double tensor_error = max_abs_diff(expected.t_next_cur, reference.t_next_cur);
    INFO("translation from the float64 solve: fused " << fused_error << " m, tensor float32 " << tensor_error << " m");
    CHECK(fused_error < 1e-5);
    CHECK(fused_error <= tensor_error + 1e-6);
    CHECK(max_abs_diff(got.R_next_cur, reference.R_next_cur) < 1e-6);
    CHECK(torch::equal(expected.valid, got.valid));
  }
}

TEST_CASE("the fused solve flags the same degenerate problems and returns their warm start", "[solver][fused]") {
  torch::Tensor R_init;
  const auto problem = mixed_batch(&R_init);
  torch::NoGradGuard no_grad;
  const auto expected = solver_with(PnpImplementation::kTensor)->forward(problem, R_init);
  const auto got = solver_with(PnpImplementation::kFused)->forward(problem, R_init);
  INFO("tensor valid " << expected.valid << ", fused valid " << got.valid);
  CHECK(torch::equal(expected.valid, got.valid));
  CHECK(torch::isfinite(got.R_next_cur).all().item<bool>());
  CHECK(torch::isfinite(got.t_next_cur).all().item<bool>());
  const auto valid = got.valid.accessor<bool, 1>();
  CHECK(valid[0]);
  CHECK(valid[5]);  // non-finite warm start: solved from identity
  for (int64_t i : {1, 2, 4, 6}) {
    CHECK_FALSE(valid[i]);
    CHECK(max_abs_diff(got.R_next_cur[i], R_init[i]) == 0.0);
    CHECK(max_abs_diff(got.t_next_cur[i], torch::zeros({3}, torch::kFloat64)) == 0.0);
  }
  const auto valid_rows = got.valid.nonzero().squeeze(1);
  CHECK(max_abs_diff(got.R_next_cur.index_select(0, valid_rows), expected.R_next_cur.index_select(0, valid_rows)) < 1e-9);
  CHECK(max_abs_diff(got.t_next_cur.index_select(0, valid_rows), expected.t_next_cur.index_select(0, valid_rows)) < 1e-8);
}

TEST_CASE("the fused solve serves inference only: gradients, history and the coupled mode take the tensor path",
          "[solver][fused]") {
  const auto data = noisy_problems(2, 50, 5);
  auto fused = solver_with(PnpImplementation::kFused);
  {
    torch::NoGradGuard no_grad;
    CHECK(fused->use_fused_solve(data.problem));
    CHECK_FALSE(solver_with(PnpImplementation::kAuto)->use_fused_solve(data.problem));  // auto: tensor on the CPU
    CHECK_FALSE(solver_with(PnpImplementation::kTensor)->use_fused_solve(data.problem));
    PnpOptions history;
    history.implementation = PnpImplementation::kFused;
    history.record_history = true;
    CHECK_FALSE(PnpSolver(history)->use_fused_solve(data.problem));
  }
  auto problem = data.problem;
  problem.forward.rotation_weights = problem.forward.rotation_weights.clone().requires_grad_(true);
  CHECK_FALSE(fused->use_fused_solve(problem));  // grad mode on, an input needs a gradient
  const auto solution = fused->forward(problem);
  REQUIRE(solution.t_next_cur.requires_grad());
  const auto gradient = torch::autograd::grad({solution.t_next_cur.sum()}, {problem.forward.rotation_weights})[0];
  CHECK(torch::isfinite(gradient).all().item<bool>());
  CHECK(gradient.abs().sum().item<double>() > 0);
}

TEST_CASE("the fused solve rejects a malformed warm start by name", "[solver][fused]") {
  const auto data = noisy_problems(2, 20, 6);
  torch::NoGradGuard no_grad;
  auto fused = solver_with(PnpImplementation::kFused);
  CHECK_THROWS_WITH(fused->forward(data.problem, torch::eye(3, torch::kFloat64).expand({3, 3, 3})),
                    Catch::Contains("expected R_init of shape [2, 3, 3]"));
  CHECK_THROWS_WITH(fused->forward(data.problem, {}, torch::zeros({2, 3}, torch::kFloat32)),
                    Catch::Contains("expected t_init as double"));
}

TEST_CASE("the fused CUDA kernel matches the host loop and the tensor solver", "[solver][fused][cuda]") {
  if (!cuda_or_skip()) return;
  REQUIRE(fused_solver_has_cuda_kernel());
  const auto data = noisy_problems(8, 4800, 23);
  const torch::Device cuda(torch::kCUDA);
  torch::NoGradGuard no_grad;
  auto fused = solver_with(PnpImplementation::kFused);
  auto tensor = solver_with(PnpImplementation::kTensor);
  for (auto dtype : {torch::kFloat64, torch::kFloat32}) {
    INFO("dtype " << dtype);
    const auto problem_cpu = converted(data.problem, torch::kCPU, dtype);
    const auto problem_gpu = converted(data.problem, cuda, dtype);
    const auto R_init = data.R_init.to(dtype), t_init = data.t_init.to(dtype);
    const auto host = fused->forward(problem_cpu, R_init, t_init);
    REQUIRE(fused->use_fused_solve(problem_gpu, R_init.to(cuda), t_init.to(cuda)));
    // auto takes the kernel on CUDA; the tensor request does not.
    CHECK(solver_with(PnpImplementation::kAuto)->use_fused_solve(problem_gpu, R_init.to(cuda), t_init.to(cuda)));
    CHECK_FALSE(tensor->use_fused_solve(problem_gpu, R_init.to(cuda), t_init.to(cuda)));
    const auto kernel = fused->forward(problem_gpu, R_init.to(cuda), t_init.to(cuda));
    const auto reference = tensor->forward(problem_gpu, R_init.to(cuda), t_init.to(cuda));
    const double same_sums = dtype == torch::kFloat64 ? 1e-10 : 1e-6;  // only the order of the sums differs
    CHECK(max_abs_diff(host.R_next_cur, kernel.R_next_cur.cpu()) < same_sums);
    CHECK(max_abs_diff(host.t_next_cur, kernel.t_next_cur.cpu()) < same_sums);
    CHECK(torch::equal(host.valid, kernel.valid.cpu()));
    const double against_tensor = dtype == torch::kFloat64 ? 1e-9 : 1e-4;
    CHECK(max_abs_diff(reference.R_next_cur, kernel.R_next_cur) < against_tensor);
    CHECK(max_abs_diff(reference.t_next_cur, kernel.t_next_cur) < against_tensor);
    CHECK(torch::equal(reference.valid, kernel.valid));
  }
  torch::Tensor R_mixed;
  const auto mixed = mixed_batch(&R_mixed);
  const auto host = fused->forward(mixed, R_mixed);
  const auto kernel = fused->forward(converted(mixed, cuda, torch::kFloat64), R_mixed.to(cuda));
  CHECK(torch::equal(host.valid, kernel.valid.cpu()));
  CHECK(torch::isfinite(kernel.R_next_cur).all().item<bool>());
  CHECK(max_abs_diff(host.R_next_cur, kernel.R_next_cur.cpu()) < 1e-10);
  CHECK(max_abs_diff(host.t_next_cur, kernel.t_next_cur.cpu()) < 1e-9);
}

TEST_CASE("the fused CUDA kernel spread over several blocks per problem keeps the host loop's answers and flags",
          "[solver][fused][cuda]") {
  if (!cuda_or_skip()) return;
  REQUIRE(fused_solver_has_cuda_kernel());
  // The degenerate batch with every direction's 50 correspondences repeated to 1600: several
  // blocks per problem (the 50 alone take one), so the shared sums and the last block's step run.
  torch::Tensor R_init;
  auto problem = mixed_batch(&R_init);
  for (auto* c : {&problem.forward, &problem.backward}) {
    c->points = c->points.repeat({1, 32, 1});
    c->bearings = c->bearings.repeat({1, 32, 1});
    c->rotation_weights = c->rotation_weights.repeat({1, 32});
    c->translation_weights = c->translation_weights.repeat({1, 32});
    c->mask = c->mask.repeat({1, 32});
  }
  REQUIRE(fused_solver_cuda_blocks(50) == 1);
  REQUIRE(fused_solver_cuda_blocks(1600) > 1);
  const torch::Device cuda(torch::kCUDA);
  torch::NoGradGuard no_grad;
  for (const int iterations : {1, 20}) {
    INFO("K = " << iterations);
    auto fused = solver_with(PnpImplementation::kFused, iterations);
    const auto host = fused->forward(problem, R_init);
    const auto kernel = fused->forward(converted(problem, cuda, torch::kFloat64), R_init.to(cuda));
    const auto again = fused->forward(converted(problem, cuda, torch::kFloat64), R_init.to(cuda));
    CHECK(torch::equal(host.valid, kernel.valid.cpu()));
    CHECK(host.valid.sum().item<int64_t>() >= 3);  // the healthy problems solve
    CHECK(max_abs_diff(host.R_next_cur, kernel.R_next_cur.cpu()) < 1e-10);
    CHECK(max_abs_diff(host.t_next_cur, kernel.t_next_cur.cpu()) < 1e-9);
    // The blocks' sums are added in a fixed order: a second solve is bit for bit the first.
    CHECK(torch::equal(kernel.R_next_cur, again.R_next_cur));
    CHECK(torch::equal(kernel.t_next_cur, again.t_next_cur));
  }
}
