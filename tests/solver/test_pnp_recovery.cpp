#include <catch2/catch.hpp>

#include <cstdio>

#include "sfvo/geometry/se3.h"
#include "sfvo/solver/synthetic_problem.h"
#include "tests/support.h"

using sfvo::PnpMode;
using sfvo::PnpOptions;
using sfvo::PnpSolver;
using namespace sfvo;
using namespace sfvo::test;

namespace {

PnpSolver make_solver(int iterations, PnpMode mode = PnpMode::kDecoupled, bool history = false) {
  PnpOptions options;
  options.iterations = iterations;
  options.mode = mode;
  options.record_history = history;
  return PnpSolver(options);
}

}  // namespace

TEST_CASE("decoupled solver recovers the exact pose from noise-free correspondences", "[solver][pnp]") {
  torch::manual_seed(7);
  SyntheticSpec spec;
  spec.batch = 32;
  const auto data = make_problem(spec);
  auto solver = make_solver(40);
  const auto solution = solver->forward(data.problem);
  CHECK(solution.valid.all().item<bool>());
  const double rot_err = rotation_error_deg(solution.R_next_cur, data.R_true).max().item<double>();
  const double trans_err = translation_error_m(solution.t_next_cur, data.t_true).max().item<double>();
  INFO("max rotation error " << rot_err << " deg, max translation error " << trans_err << " m");
  CHECK(rot_err < 1e-4);
  CHECK(trans_err < 1e-5);
}

TEST_CASE("coupled least-squares solver recovers the exact pose from noise-free correspondences", "[solver][pnp]") {
  torch::manual_seed(8);
  SyntheticSpec spec;
  spec.batch = 32;
  const auto data = make_problem(spec);
  auto forward_weights = data.problem;
  forward_weights.forward.translation_weights = torch::Tensor();
  forward_weights.backward.translation_weights = torch::Tensor();
  auto solver = make_solver(20, PnpMode::kCoupled);
  const auto solution = solver->forward(forward_weights);
  CHECK(solution.valid.all().item<bool>());
  CHECK(rotation_error_deg(solution.R_next_cur, data.R_true).max().item<double>() < 1e-4);
  CHECK(translation_error_m(solution.t_next_cur, data.t_true).max().item<double>() < 1e-5);
}

TEST_CASE("solver works from one direction alone", "[solver][pnp]") {
  torch::manual_seed(9);
  auto data = make_problem({});
  for (bool keep_forward : {true, false}) {
    auto problem = data.problem;
    if (keep_forward) problem.backward = {};
    else problem.forward = {};
    const auto solution = make_solver(40)->forward(problem);
    CHECK(solution.valid.all().item<bool>());
    CHECK(rotation_error_deg(solution.R_next_cur, data.R_true).max().item<double>() < 1e-4);
    CHECK(translation_error_m(solution.t_next_cur, data.t_true).max().item<double>() < 1e-5);
  }
}

TEST_CASE("float32 solver agrees with float64 to float precision", "[solver][pnp]") {
  torch::manual_seed(10);
  const auto data = make_problem({});
  auto problem32 = data.problem;
  for (auto* c : {&problem32.forward, &problem32.backward}) {
    c->points = c->points.to(torch::kFloat32);
    c->bearings = c->bearings.to(torch::kFloat32);
    c->rotation_weights = c->rotation_weights.to(torch::kFloat32);
    c->translation_weights = c->translation_weights.to(torch::kFloat32);
  }
  const auto solution = make_solver(30)->forward(problem32);
  CHECK(solution.R_next_cur.scalar_type() == torch::kFloat32);
  CHECK(rotation_error_deg(solution.R_next_cur.to(torch::kFloat64), data.R_true).max().item<double>() < 5e-3);
  CHECK(translation_error_m(solution.t_next_cur.to(torch::kFloat64), data.t_true).max().item<double>() < 5e-4);
}


TEST_CASE("solver converges within the iteration counts stated in docs/solver.md", "[solver][pnp][convergence]") {
  torch::manual_seed(12);
  SyntheticSpec spec;
  spec.batch = 64;
  auto data = make_problem(spec);
  corrupt_observations(data.problem.forward, 0.5, 0.0, 500.0, 1.0);
  corrupt_observations(data.problem.backward, 0.5, 0.0, 500.0, 1.0);
  auto solver = make_solver(30, PnpMode::kDecoupled, true);
  const auto cold = solver->forward(data.problem);
  // Warm start: the motion of the previous frame, which in a smooth trajectory is a few degrees
  // and tens of centimetres away from this one.
  const auto R_prev = torch::bmm(random_rotations(spec.batch, 3.0, torch::kFloat64), data.R_true);
  const auto t_prev = data.t_true + random_translations(spec.batch, 0.3, torch::kFloat64);
  const auto warm = solver->forward(data.problem, R_prev, t_prev);
  const auto& final_cold = cold.history.back();
  std::printf("iteration  cold: rot deg / trans m (change to final)   warm: rot deg / trans m\n");
  int settled_cold = -1, settled_warm = -1;
  for (size_t k = 0; k < cold.history.size(); ++k) {
    const double rc = rotation_error_deg(cold.history[k].first, final_cold.first).max().item<double>();
    const double tc = translation_error_m(cold.history[k].second, final_cold.second).max().item<double>();
    const double rw = rotation_error_deg(warm.history[k].first, final_cold.first).max().item<double>();
    const double tw = translation_error_m(warm.history[k].second, final_cold.second).max().item<double>();
    std::printf("%9zu  %10.2e / %10.2e %22s %10.2e / %10.2e\n", k + 1, rc, tc, "", rw, tw);
    // "Settled": within 1e-3 deg and 1 mm of the converged pose, far below the noise-induced error.
    if (settled_cold < 0 && rc < 1e-3 && tc < 1e-3) settled_cold = static_cast<int>(k + 1);
    if (settled_warm < 0 && rw < 1e-3 && tw < 1e-3) settled_warm = static_cast<int>(k + 1);
  }
  std::printf("settled after %d iterations from identity, %d warm-started\n", settled_cold, settled_warm);
  CHECK(settled_cold > 0);
  CHECK(settled_cold <= 15);
  CHECK(settled_warm > 0);
  CHECK(settled_warm < settled_cold);
}

TEST_CASE("with uniform weights over 1-80 m the alternation drifts away while the coupled solver converges",
          "[solver][pnp][convergence]") {
  // The property behind the decoupled weights (docs/solver.md): a translation error dt biases the
  // Wahba step by about dt / Z over the rotation weights, and a rotation error biases the linear
  // translation step by about dtheta * Z over the translation weights; the loop gain is the ratio
  // of those depth averages, above 1 when both use the same weights on a wide depth range.
  torch::manual_seed(13);
  SyntheticSpec spec;
  spec.batch = 16;
  auto data = make_problem(spec);
  for (auto* c : {&data.problem.forward, &data.problem.backward}) {
    c->rotation_weights = torch::ones_like(c->rotation_weights);
    c->translation_weights = torch::ones_like(c->translation_weights);
  }
  const auto decoupled = make_solver(20)->forward(data.problem);
  CHECK(rotation_error_deg(decoupled.R_next_cur, data.R_true).median().item<double>() > 10.0);
  auto shared = data.problem;
  shared.forward.translation_weights = torch::Tensor();
  shared.backward.translation_weights = torch::Tensor();
  const auto coupled = make_solver(20, PnpMode::kCoupled)->forward(shared);
  CHECK(rotation_error_deg(coupled.R_next_cur, data.R_true).max().item<double>() < 1e-4);
  CHECK(translation_error_m(coupled.t_next_cur, data.t_true).max().item<double>() < 1e-5);
}

TEST_CASE("the solver with the quaternion Wahba update solves as with the SVD", "[solver][pnp][quaternion]") {
  torch::manual_seed(23);
  sfvo::SyntheticSpec spec;
  spec.batch = 6;
  auto synthetic = sfvo::make_problem(spec);
  sfvo::add_observation_noise(synthetic.problem, 0.5, 0.1, 500.0);
  sfvo::PnpOptions svd_options;
  svd_options.wahba = sfvo::WahbaMethod::kSvd;
  auto quaternion_options = svd_options;
  quaternion_options.wahba = sfvo::WahbaMethod::kQuaternion;
  const auto a = sfvo::PnpSolver(svd_options)->forward(synthetic.problem);
  const auto b = sfvo::PnpSolver(quaternion_options)->forward(synthetic.problem);
  CHECK(a.valid.equal(b.valid));
  CHECK((a.R_next_cur - b.R_next_cur).abs().max().item<double>() < 1e-8);
  CHECK((a.t_next_cur - b.t_next_cur).abs().max().item<double>() < 1e-8);
  CHECK(sfvo::rotation_error_deg(b.R_next_cur, synthetic.R_true).max().item<double>() < 1.0);
}
