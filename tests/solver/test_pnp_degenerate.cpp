#include <catch2/catch.hpp>

#include <limits>

#include "sfvo/solver/synthetic_problem.h"
#include "tests/support.h"

using namespace sfvo;
using namespace sfvo::test;

namespace {

// Runs the solver, and backpropagates a loss through it; returns the solution after checking
// that values and every input gradient are finite.
sfvo::PnpSolution solve_and_check_finite(sfvo::PnpProblem problem, sfvo::PnpMode mode = sfvo::PnpMode::kDecoupled) {
  std::vector<torch::Tensor> inputs;
  for (auto* c : {&problem.forward, &problem.backward}) {
    if (!c->defined()) continue;
    c->points = c->points.clone().requires_grad_(true);
    c->bearings = c->bearings.clone().requires_grad_(true);
    c->rotation_weights = c->rotation_weights.clone().requires_grad_(true);
    inputs.insert(inputs.end(), {c->points, c->bearings, c->rotation_weights});
    if (mode == sfvo::PnpMode::kDecoupled) {
      c->translation_weights = c->translation_weights.clone().requires_grad_(true);
      inputs.push_back(c->translation_weights);
    } else {
      c->translation_weights = torch::Tensor();
    }
  }
  sfvo::PnpOptions options;
  options.mode = mode;
  const auto solution = sfvo::PnpSolver(options)->forward(problem);
  CHECK(torch::isfinite(solution.R_next_cur).all().item<bool>());
  CHECK(torch::isfinite(solution.t_next_cur).all().item<bool>());
  const auto loss = solution.R_next_cur.sum() + solution.t_next_cur.sum();
  const auto grads = torch::autograd::grad({loss}, inputs, {}, false, false, /*allow_unused=*/true);
  for (const auto& g : grads) {
    if (g.defined()) CHECK(torch::isfinite(g).all().item<bool>());
  }
  return solution;
}

SyntheticProblem small_problem(int64_t batch = 1, int64_t points = 20) {
  SyntheticSpec spec;
  spec.batch = batch;
  spec.points = points;
  return make_problem(spec);
}

void set_weights(sfvo::Correspondences& c, const torch::Tensor& w) {
  c.rotation_weights = w;
  c.translation_weights = w.clone();
}

}  // namespace

TEST_CASE("all-zero weights give an invalid, finite solution equal to the warm start", "[solver][degenerate]") {
  torch::manual_seed(21);
  for (auto mode : {sfvo::PnpMode::kDecoupled, sfvo::PnpMode::kCoupled}) {
    auto data = small_problem();
    set_weights(data.problem.forward, torch::zeros_like(data.problem.forward.rotation_weights));
    set_weights(data.problem.backward, torch::zeros_like(data.problem.backward.rotation_weights));
    const auto solution = solve_and_check_finite(data.problem, mode);
    CHECK_FALSE(solution.valid.any().item<bool>());
    CHECK(max_abs_diff(solution.R_next_cur, torch::eye(3, torch::kFloat64).unsqueeze(0)) == 0.0);
    CHECK(max_abs_diff(solution.t_next_cur, torch::zeros({1, 3}, torch::kFloat64)) == 0.0);
  }
}

TEST_CASE("fewer than three weighted correspondences are invalid", "[solver][degenerate]") {
  torch::manual_seed(22);
  auto data = small_problem();
  auto w = torch::zeros_like(data.problem.forward.rotation_weights);
  w.index_put_({0, torch::indexing::Slice(0, 2)}, 1.0);
  set_weights(data.problem.forward, w);
  data.problem.backward = {};
  const auto solution = solve_and_check_finite(data.problem);
  CHECK_FALSE(solution.valid.item<bool>());
}

TEST_CASE("collinear points leave the rotation unobservable and are flagged", "[solver][degenerate]") {
  torch::manual_seed(23);
  auto data = small_problem();
  // All points on one line through the camera centre: every a_i is the same vector.
  const auto depths = torch::linspace(2.0, 40.0, 20, torch::kFloat64).view({1, 20, 1});
  const auto direction = normalized(torch::tensor({0.1, -0.2, 1.0}, torch::kFloat64)).view({1, 1, 3});
  auto& f = data.problem.forward;
  f.points = depths * direction;
  f.bearings = normalized(torch::bmm(f.points, data.R_true.transpose(1, 2)) + data.t_true.unsqueeze(1));
  data.problem.backward = {};
  const auto solution = solve_and_check_finite(data.problem);
  CHECK_FALSE(solution.valid.item<bool>());
}

TEST_CASE("coplanar points still determine the pose", "[solver][degenerate]") {
  torch::manual_seed(24);
  auto data = small_problem(2, 100);
  // All forward points on the ground plane 1.5 m below the camera (y down), 2-60 m ahead.
  auto& f = data.problem.forward;
  const auto Z = 2.0 + 58.0 * torch::rand({2, 100}, torch::kFloat64);
  const auto X = (torch::rand({2, 100}, torch::kFloat64) - 0.5) * 20.0;
  f.points = torch::stack({X, torch::full_like(Z, 1.5), Z}, -1);
  f.bearings = normalized(torch::bmm(f.points, data.R_true.transpose(1, 2)) + data.t_true.unsqueeze(1));
  set_depth_structured_weights(f);
  data.problem.backward = {};
  const auto solution = solve_and_check_finite(data.problem);
  CHECK(solution.valid.all().item<bool>());
  CHECK(rotation_error_deg(solution.R_next_cur, data.R_true).max().item<double>() < 1e-3);
  CHECK(translation_error_m(solution.t_next_cur, data.t_true).max().item<double>() < 1e-3);
}

TEST_CASE("points at infinity and NaN observations are ignored, not propagated", "[solver][degenerate]") {
  torch::manual_seed(25);
  auto data = small_problem(1, 50);
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto points = data.problem.forward.points.clone();
  points.index_put_({0, 0, 2}, inf);
  points.index_put_({0, 1, 0}, nan);
  data.problem.forward.points = points;
  auto bearings = data.problem.backward.bearings.clone();
  bearings.index_put_({0, 3}, nan);
  data.problem.backward.bearings = bearings;
  auto w = data.problem.backward.translation_weights.clone();
  w.index_put_({0, 4}, inf);
  data.problem.backward.translation_weights = w;
  const auto solution = solve_and_check_finite(data.problem);
  CHECK(solution.valid.item<bool>());
  CHECK(rotation_error_deg(solution.R_next_cur, data.R_true).item<double>() < 1e-3);
  // The inf translation weight is dropped, not allowed to take over the translation step.
  CHECK(translation_error_m(solution.t_next_cur, data.t_true).item<double>() < 1e-3);
}

TEST_CASE("finite points whose products overflow float32 give an invalid finite solution, no exception",
          "[solver][degenerate]") {
  torch::manual_seed(26);
  auto data = small_problem(2, 30);
  for (auto* c : {&data.problem.forward, &data.problem.backward}) {
    c->points = c->points.to(torch::kFloat32);
    c->bearings = c->bearings.to(torch::kFloat32);
    c->rotation_weights = c->rotation_weights.to(torch::kFloat32);
    c->translation_weights = c->translation_weights.to(torch::kFloat32);
  }
  // Problem 1: forward depths near float32's limit, whose squares would overflow to inf: ignored,
  // the backward direction alone still gives the pose.
  auto points = data.problem.forward.points.clone();
  points.select(0, 1).mul_(3e37f);
  data.problem.forward.points = points;
  const auto one_direction = solve_and_check_finite(data.problem);
  CHECK(one_direction.valid.all().item<bool>());
  CHECK(rotation_error_deg(one_direction.R_next_cur.to(torch::kFloat64), data.R_true).max().item<double>() < 1e-2);
  // Both directions of problem 1 that far: nothing is left to solve it with.
  auto back = data.problem.backward.points.clone();
  back.select(0, 1).mul_(3e37f);
  data.problem.backward.points = back;
  const auto none_left = solve_and_check_finite(data.problem);
  CHECK(none_left.valid[0].item<bool>());
  CHECK_FALSE(none_left.valid[1].item<bool>());
}

TEST_CASE("identical bearings make the translation unobservable and are flagged", "[solver][degenerate]") {
  torch::manual_seed(26);
  auto data = small_problem();
  // One direction: every observation along the optical axis leaves the translation along it free.
  data.problem.forward.bearings = torch::tensor({0.0, 0.0, 1.0}, torch::kFloat64).view({1, 1, 3}).expand({1, 20, 3}).clone();
  data.problem.backward = {};
  const auto solution = solve_and_check_finite(data.problem);
  CHECK_FALSE(solution.valid.item<bool>());
}

TEST_CASE("repeated singular values of H keep the backward pass finite", "[solver][degenerate]") {
  // Three orthogonal unit points at equal depth and equal weights, observed with zero motion:
  // H is a multiple of the identity, all three singular values are equal.
  const auto points = torch::tensor({{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}, {-1.0, 0.0, 0.0}, {0.0, -1.0, 0.0}, {0.0, 0.0, -1.0}},
                                    torch::kFloat64)
                          .unsqueeze(0) * 5.0;
  sfvo::PnpProblem problem;
  problem.forward = {points, normalized(points), torch::ones({1, 6}, torch::kFloat64), torch::ones({1, 6}, torch::kFloat64), {}};
  const auto solution = solve_and_check_finite(problem);
  CHECK(rotation_error_deg(solution.R_next_cur, torch::eye(3, torch::kFloat64).unsqueeze(0)).item<double>() < 1e-6);
}

TEST_CASE("a batch mixing valid and invalid problems solves the valid ones exactly", "[solver][degenerate]") {
  torch::manual_seed(27);
  auto data = small_problem(4, 100);
  for (auto* c : {&data.problem.forward, &data.problem.backward}) {
    c->rotation_weights[1].zero_();  // problem 1: no weight at all
    c->translation_weights[1].zero_();
  }
  auto bearings = data.problem.forward.bearings.clone();
  bearings[3].fill_(std::numeric_limits<double>::quiet_NaN());  // problem 3: forward all NaN, backward fine
  data.problem.forward.bearings = bearings;
  const auto R_warm = random_rotations(4, 5.0, torch::kFloat64);
  const auto t_warm = random_translations(4, 0.5, torch::kFloat64);
  sfvo::PnpOptions options;
  options.iterations = 40;
  const auto solution = sfvo::PnpSolver(options)->forward(data.problem, R_warm, t_warm);
  const auto valid = solution.valid;
  CHECK(valid[0].item<bool>());
  CHECK_FALSE(valid[1].item<bool>());
  CHECK(valid[2].item<bool>());
  CHECK(valid[3].item<bool>());
  CHECK(max_abs_diff(solution.R_next_cur[1], R_warm[1]) == 0.0);
  CHECK(max_abs_diff(solution.t_next_cur[1], t_warm[1]) == 0.0);
  for (int b : {0, 2, 3}) {
    CHECK(rotation_error_deg(solution.R_next_cur[b].unsqueeze(0), data.R_true[b].unsqueeze(0)).item<double>() < 1e-4);
    CHECK(translation_error_m(solution.t_next_cur[b].unsqueeze(0), data.t_true[b].unsqueeze(0)).item<double>() < 1e-5);
  }
}

TEST_CASE("shape, dtype and device mismatches name the argument", "[solver][errors]") {
  auto data = small_problem(2, 10);
  sfvo::PnpSolver solver;
  auto bad_shape = data.problem;
  bad_shape.backward.rotation_weights = torch::ones({2, 9}, torch::kFloat64);
  CHECK_THROWS_WITH(solver->forward(bad_shape), Catch::Contains("backward.rotation_weights") && Catch::Contains("[2, 10]"));
  auto bad_dtype = data.problem;
  bad_dtype.forward.bearings = bad_dtype.forward.bearings.to(torch::kFloat32);
  CHECK_THROWS_WITH(solver->forward(bad_dtype), Catch::Contains("forward.bearings") && Catch::Contains("Float"));
  CHECK_THROWS_WITH(solver->forward(data.problem, torch::eye(3, torch::kFloat64)), Catch::Contains("R_init"));
  auto bad_mask = data.problem;
  bad_mask.forward.mask = torch::ones({2, 10}, torch::kFloat64);
  CHECK_THROWS_WITH(solver->forward(bad_mask), Catch::Contains("forward.mask") && Catch::Contains("bool"));
  sfvo::PnpOptions options;
  options.iterations = 0;
  CHECK_THROWS_WITH(sfvo::PnpSolver(options), Catch::Contains("solver.iterations = 0 violates > 0"));
}

TEST_CASE("solver on CUDA matches the CPU", "[solver][cuda]") {
  if (!cuda_or_skip()) return;
  torch::manual_seed(28);
  const auto data = small_problem(8, 500);
  auto on_gpu = data.problem;
  for (auto* c : {&on_gpu.forward, &on_gpu.backward}) {
    c->points = c->points.cuda();
    c->bearings = c->bearings.cuda();
    c->rotation_weights = c->rotation_weights.cuda();
    c->translation_weights = c->translation_weights.cuda();
  }
  for (auto implementation : {sfvo::PnpImplementation::kTensor, sfvo::PnpImplementation::kFused}) {
    INFO("solver.implementation " << sfvo::to_string(implementation));
    sfvo::PnpOptions options;
    options.implementation = implementation;
    sfvo::PnpSolver solver(options);
    const auto cpu = solver->forward(data.problem);
    const auto gpu = solver->forward(on_gpu);
    CHECK(max_abs_diff(cpu.R_next_cur, gpu.R_next_cur) < 1e-9);
    CHECK(max_abs_diff(cpu.t_next_cur, gpu.t_next_cur) < 1e-9);
    CHECK(torch::equal(cpu.valid, gpu.valid.cpu()));
  }
}

TEST_CASE("vanishing translation weights (a collapsed confidence) solve as at unit scale, gradients finite, in float32",
          "[solver][degenerate]") {
  // A confidence head whose translation sigmoid saturates gives weights of 1e-20 and below: the
  // normal equations then hold products far under float32's normal range, and 1/det in the
  // backward pass overflowed (issue 8's decoupled arm). The solve is invariant to the weights'
  // scale, so it must give the unit-scale answer.
  torch::manual_seed(28);
  SyntheticSpec spec;
  spec.batch = 2;
  spec.points = 200;
  spec.dtype = torch::kFloat32;
  const auto data = make_problem(spec);
  sfvo::PnpOptions options;
  const auto reference = sfvo::PnpSolver(options)->forward(data.problem);
  REQUIRE(reference.valid.all().item<bool>());
  for (double scale : {1e-12, 1e-20, 1e-28}) {
    INFO("translation weights scaled by " << scale);
    auto problem = data.problem;
    problem.forward.translation_weights = problem.forward.translation_weights * scale;
    problem.backward.translation_weights = problem.backward.translation_weights * scale;
    const auto solution = solve_and_check_finite(problem);
    CHECK(solution.valid.all().item<bool>());
    CHECK(rotation_error_deg(solution.R_next_cur, reference.R_next_cur).max().item<double>() < 1e-3);
    CHECK((solution.t_next_cur - reference.t_next_cur).abs().max().item<double>() < 1e-4);
  }
  // Below 1e-30 (or at 0) the weights carry nothing: the problem has no translation constraint,
  // which float32's 0 or denormal det(A) must not turn into 0/0 in the backward pass.
  for (double scale : {1e-35, 0.0}) {
    INFO("translation weights scaled by " << scale);
    auto problem = data.problem;
    problem.forward.translation_weights = problem.forward.translation_weights * scale;
    problem.backward.translation_weights = problem.backward.translation_weights * scale;
    CHECK_FALSE(solve_and_check_finite(problem).valid.any().item<bool>());
  }
}
