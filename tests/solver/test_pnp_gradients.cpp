#include <catch2/catch.hpp>

#include "sfvo/solver/synthetic_problem.h"
#include "tests/support.h"

using namespace sfvo;
using namespace sfvo::test;

namespace {

// A scalar function of the solver output with generic coefficients, so no gradient vanishes by symmetry.
torch::Tensor scalar_of(const sfvo::PnpSolution& s, const torch::Tensor& gR, const torch::Tensor& gt) {
  return (s.R_next_cur * gR).sum() + (s.t_next_cur * gt).sum();
}

void check_gradients(sfvo::PnpMode mode) {
  torch::manual_seed(31);
  SyntheticSpec spec;
  spec.batch = 1;
  spec.points = 12;
  spec.max_depth_m = 20.0;
  auto data = make_problem(spec);
  // Noisy observations and non-uniform weights: at an exact solution some derivatives vanish.
  for (auto* c : {&data.problem.forward, &data.problem.backward}) {
    c->bearings = normalized(c->bearings + 0.01 * torch::randn_like(c->bearings));
    c->rotation_weights = 0.2 + 0.8 * torch::rand_like(c->rotation_weights);
    c->translation_weights = mode == sfvo::PnpMode::kCoupled ? torch::Tensor() : 0.2 + 0.8 * torch::rand_like(c->rotation_weights);
  }
  sfvo::PnpOptions options;
  options.mode = mode;
  options.iterations = 6;
  sfvo::PnpSolver solver(options);
  const auto gR = torch::randn({1, 3, 3}, torch::kFloat64);
  const auto gt = torch::randn({1, 3}, torch::kFloat64);

  std::vector<torch::Tensor*> inputs;
  for (auto* c : {&data.problem.forward, &data.problem.backward}) {
    inputs.push_back(&c->points);
    inputs.push_back(&c->bearings);
    inputs.push_back(&c->rotation_weights);
    if (c->translation_weights.defined()) inputs.push_back(&c->translation_weights);
  }
  std::vector<torch::Tensor> leaves;
  for (auto* t : inputs) {
    *t = t->detach().clone().requires_grad_(true);
    leaves.push_back(*t);
  }
  const auto analytic = torch::autograd::grad({scalar_of(solver->forward(data.problem), gR, gt)}, leaves);

  const double h = 1e-6;
  double worst = 0.0;
  for (size_t k = 0; k < inputs.size(); ++k) {
    for (int sample = 0; sample < 6; ++sample) {
      const int64_t index = (sample * 7 + 3) % inputs[k]->numel();
      // The problem with input k perturbed at one entry (the copy shares every other tensor).
      auto evaluate = [&](double delta) {
        torch::NoGradGuard no_grad;
        auto problem = data.problem;
        for (auto* c : {&problem.forward, &problem.backward}) {
          for (auto* field : {&c->points, &c->bearings, &c->rotation_weights, &c->translation_weights}) {
            if (!field->defined() || !field->is_same(*inputs[k])) continue;
            auto perturbed = field->detach().clone();
            perturbed.view(-1)[index] += delta;
            *field = perturbed;
          }
        }
        return scalar_of(solver->forward(problem), gR, gt).item<double>();
      };
      const double numeric = (evaluate(h) - evaluate(-h)) / (2 * h);
      const double exact = analytic[k].reshape(-1)[index].item<double>();
      worst = std::max(worst, std::abs(numeric - exact) / std::max(1.0, std::abs(numeric)));
    }
  }
  INFO("worst relative gradient error " << worst);
  CHECK(worst < 1e-5);
}

}  // namespace

TEST_CASE("decoupled solver gradients match central differences", "[solver][gradients]") {
  check_gradients(sfvo::PnpMode::kDecoupled);
}

TEST_CASE("coupled solver gradients match central differences", "[solver][gradients]") {
  check_gradients(sfvo::PnpMode::kCoupled);
}
