#include "sfvo/experiment/convergence_study.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "sfvo/core/error.h"
#include "sfvo/experiment/sfvo_task.h"
#include "sfvo/geometry/so3.h"

namespace sfvo::experiment {
namespace {

// errors[iteration][pair] -> the median over the pairs per iteration.
std::vector<double> medians(const std::vector<std::vector<double>>& errors) {
  std::vector<double> out;
  for (auto v : errors) {
    std::sort(v.begin(), v.end());
    out.push_back(v.empty() ? NAN : v[v.size() / 2]);
  }
  return out;
}

}  // namespace

int settles_at(const std::vector<double>& errors) {
  if (errors.empty()) throw std::invalid_argument("settles_at: expected at least one error, got none");
  const double final_error = errors.back();
  const double band = std::max(0.05 * final_error, 1e-4);
  int first = static_cast<int>(errors.size());
  for (int i = static_cast<int>(errors.size()) - 1; i >= 0 && std::abs(errors[i] - final_error) <= band; --i) first = i + 1;
  return first;
}

ConvergenceStudy study_convergence(model::SfvoNetwork network, const dataset::StereoPairDataset& pairs, size_t count,
                                   int iterations, std::optional<OracleFields> oracle, const std::string& sequence_name) {
  if (iterations < 1 || iterations > 1000) {
    throw InputError(sequence_name + ": expected 1..1000 solver iterations, got " + std::to_string(iterations));
  }
  auto solver_options = network->solver()->options();
  solver_options.iterations = iterations;
  solver_options.record_history = true;
  PnpSolver solver(solver_options);
  // The oracle needs frame t+1's disparity: the next pair's.
  const size_t usable = oracle && pairs.size() > 0 ? pairs.size() - 1 : pairs.size();
  count = count == 0 ? usable : std::min(count, usable);
  if (count < 2) throw InputError(sequence_name + ": expected at least 2 frame pairs with ground truth");

  // errors[start][iteration][pair], start 0 from the identity, 1 warm
  std::vector<std::vector<double>> rotation[2], translation[2];
  for (int s = 0; s < 2; ++s) rotation[s].assign(iterations, {}), translation[s].assign(iterations, {});
  torch::NoGradGuard no_grad;
  torch::Tensor R_previous, t_previous;
  for (size_t k = 0; k < count; ++k) {
    const auto batch = dataset::collate({pairs.get(k, 0)});
    auto inputs = network_inputs(batch);
    inputs.solve = false;
    auto out = network->forward(inputs);
    if (oracle) {
      const auto next = dataset::collate({pairs.get(k + 1, 0)});
      out.correspondences = oracle_correspondences(out, batch, next, *oracle, network->options().min_disparity);
    }
    const auto problem = model::pnp_problem(out);
    const auto T = batch.T_next_cur.to(torch::kFloat64);
    const auto R_true = T.narrow(1, 0, 3).narrow(2, 0, 3), t_true = T.narrow(1, 0, 3).select(2, 3);
    const auto from_identity = solver->forward(problem);
    for (int start = 0; start < 2; ++start) {
      if (start == 1 && !R_previous.defined()) continue;
      const auto solution = start == 0 ? from_identity : solver->forward(problem, R_previous, t_previous);
      for (int i = 0; i < iterations; ++i) {
        const auto& [R, t] = solution.history.at(i);
        const auto dR = torch::matmul(R.to(torch::kFloat64), R_true.transpose(1, 2));
        rotation[start][i].push_back(rotation_angle(dR).item<double>() * 180.0 / M_PI);
        translation[start][i].push_back((t.to(torch::kFloat64) - t_true).norm().item<double>());
      }
    }
    R_previous = from_identity.R_next_cur;
    t_previous = from_identity.t_next_cur;
  }
  ConvergenceStudy study;
  study.sequence = sequence_name;
  study.pairs = count;
  study.iterations = iterations;
  study.mode = solver_options.mode;
  study.from_identity = {medians(rotation[0]), medians(translation[0])};
  study.warm_started = {medians(rotation[1]), medians(translation[1])};
  return study;
}

}  // namespace sfvo::experiment
