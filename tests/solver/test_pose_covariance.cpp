#include <catch2/catch.hpp>

#include "sfvo/geometry/so3.h"
#include "sfvo/solver/pose_covariance.h"
#include "sfvo/solver/synthetic_problem.h"

using namespace sfvo;

namespace {

// B copies of one pose problem whose 3D points carry isotropic Gaussian noise of sigma metres
// (bearings exact): the object-space residuals then have exactly the noise model of the covariance.
struct PerturbedProblems {
  PnpProblem problem;
  torch::Tensor R_true, t_true;  // [B, 3, 3], [B, 3]
};

PerturbedProblems perturbed_problems(int64_t batch, int64_t points, double sigma) {
  SyntheticSpec spec;
  spec.batch = 1;
  spec.points = points;
  spec.min_depth_m = 2.0;
  spec.max_depth_m = 20.0;
  spec.max_angle_deg = 5.0;
  spec.max_translation_m = 1.0;
  const auto clean = make_problem(spec);
  PerturbedProblems out;
  out.R_true = clean.R_true.expand({batch, 3, 3}).contiguous();
  out.t_true = clean.t_true.expand({batch, 3}).contiguous();
  auto noisy = [&](const Correspondences& c) {
    Correspondences n;
    n.points = c.points.expand({batch, points, 3}) + sigma * torch::randn({batch, points, 3}, torch::kFloat64);
    n.bearings = c.bearings.expand({batch, points, 3}).contiguous();
    n.rotation_weights = torch::ones({batch, points}, torch::kFloat64);
    return n;
  };
  out.problem.forward = noisy(clean.problem.forward);
  out.problem.backward = noisy(clean.problem.backward);
  return out;
}

PnpSolution solve(const PerturbedProblems& p) {
  PnpOptions options;
  options.mode = PnpMode::kCoupled;
  options.iterations = 15;
  return PnpSolver(options)->forward(p.problem, p.R_true, p.t_true);
}

double predicted_trace(int64_t points, double sigma) {
  const auto p = perturbed_problems(8, points, sigma);
  const auto s = solve(p);
  const auto cov = pose_covariance(p.problem, s.R_next_cur, s.t_next_cur);
  REQUIRE(cov.valid.all().item<bool>());
  return cov.covariance.diagonal(0, 1, 2).sum(1).mean().item<double>();
}

}  // namespace

TEST_CASE("pose covariance matches the spread of solutions over noisy draws", "[solver][covariance]") {
  torch::manual_seed(11);
  const int64_t draws = 400;
  const auto p = perturbed_problems(draws, 150, 0.02);
  const auto s = solve(p);
  REQUIRE(s.valid.all().item<bool>());
  const auto phi = so3_log(torch::bmm(s.R_next_cur, p.R_true.transpose(1, 2)));  // left perturbation
  const auto errors = torch::cat({phi, s.t_next_cur - p.t_true}, 1);              // [draws, 6]
  const auto centred = errors - errors.mean(0, true);
  const auto empirical = torch::mm(centred.t(), centred) / static_cast<double>(draws - 1);  // [6, 6]
  const auto cov = pose_covariance(p.problem, s.R_next_cur, s.t_next_cur);
  REQUIRE(cov.valid.all().item<bool>());
  const auto predicted = cov.covariance.mean(0);  // [6, 6]
  // Measured ratios 0.91 to 1.01; 400 draws estimate a variance to about 7 %.
  // The residual variance estimates sigma² of the projected noise.
  CHECK(cov.residual_variance.mean().item<double>() == Approx(0.02 * 0.02).epsilon(0.1));
  for (int k = 0; k < 6; ++k) {
    const double ratio = predicted[k][k].item<double>() / empirical[k][k].item<double>();
    INFO("parameter " << k << ": predicted / empirical variance " << ratio);
    CHECK(ratio > 0.75);
    CHECK(ratio < 1.33);
  }
}

TEST_CASE("pose covariance shrinks with more points and grows with noise", "[solver][covariance]") {
  torch::manual_seed(12);
  const double base = predicted_trace(100, 0.02);
  const double more_points = predicted_trace(400, 0.02);
  const double more_noise = predicted_trace(100, 0.08);
  INFO("trace: base " << base << ", 4x points " << more_points << ", 4x noise " << more_noise);
  CHECK(more_points < base / 2.0);
  CHECK(more_noise > base * 8.0);
}

TEST_CASE("pose covariance is invalid and zero for too few correspondences", "[solver][covariance]") {
  torch::manual_seed(13);
  const auto p = perturbed_problems(2, 150, 0.02);
  PnpProblem tiny;
  tiny.forward = {p.problem.forward.points.narrow(1, 0, 2), p.problem.forward.bearings.narrow(1, 0, 2),
                  p.problem.forward.rotation_weights.narrow(1, 0, 2), {}, {}};
  const auto cov = pose_covariance(tiny, p.R_true, p.t_true);
  CHECK_FALSE(cov.valid.any().item<bool>());
  CHECK(cov.covariance.abs().sum().item<double>() == 0.0);
}
