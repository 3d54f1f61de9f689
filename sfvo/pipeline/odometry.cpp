#include "sfvo/pipeline/odometry.h"

#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "sfvo/core/timer.h"
#include "sfvo/solver/pose_covariance.h"

namespace sfvo::pipeline {

void OdometryOptions::validate() const {
  std::ostringstream problems;
  try {
    solver.validate();
  } catch (const std::invalid_argument& e) {
    problems << " " << e.what() << ";";
  }
  if (!(depth_split_softness > 0)) problems << " depth_split_softness = " << depth_split_softness << " violates > 0;";
  if (!(min_weight_mass >= 0)) problems << " min_weight_mass = " << min_weight_mass << " violates >= 0;";
  if (!(min_flow_consistency >= 0 && min_flow_consistency <= 1))
    problems << " min_flow_consistency = " << min_flow_consistency << " violates 0 <= x <= 1;";
  if (!problems.str().empty()) throw std::invalid_argument("odometry:" + problems.str());
}

Odometry::Odometry(const OdometryOptions& options, std::unique_ptr<CorrespondenceSource> source)
    : options_(options), source_(std::move(source)), solver_(options.solver) {
  options_.validate();
  if (!source_) throw std::invalid_argument("odometry: expected a correspondence source, got none");
}

void Odometry::reset(size_t index, const Eigen::Isometry3d& T_w_c) {
  index_ = index;
  T_w_c_ = T_w_c;
  T_next_cur_ = Eigen::Isometry3d::Identity();
}

namespace {

torch::Tensor to_tensor(const Eigen::Matrix3d& R) {
  auto out = torch::empty({1, 3, 3}, torch::kFloat64);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out[0][r][c] = R(r, c);
  return out;
}

// Weighted mean of the angle between each bearing and its predicted direction, radians.
double mean_angular_residual(const PnpProblem& problem, const torch::Tensor& R, const torch::Tensor& t) {
  double sum = 0.0, weight = 0.0;
  auto add = [&](const Correspondences& c, bool forward) {
    if (!c.defined() || c.points.size(1) == 0) return;
    const auto predicted = forward ? torch::bmm(c.points, R.transpose(1, 2)) + t.unsqueeze(1)  // R X + t
                                   : torch::bmm(c.points - t.unsqueeze(1), R);                // R^T (X - t)
    const auto unit = predicted / predicted.norm(2, -1, true).clamp_min(1e-12);
    const auto angle = torch::acos((unit * c.bearings).sum(-1).clamp(-1.0, 1.0));  // [1, N]
    sum += (angle * c.rotation_weights).sum().item<double>();
    weight += c.rotation_weights.sum().item<double>();
  };
  add(problem.forward, true);
  add(problem.backward, false);
  return weight > 0 ? sum / weight : 0.0;
}

// The decoupled weights of OdometryOptions::depth_split_softness from the confidence c.
void split_by_depth(Correspondences& c, double Z0, double softness) {
  const auto Z = c.points.select(2, 2);
  const auto confidence = c.rotation_weights;
  c.rotation_weights = confidence * torch::sigmoid((Z - Z0) / (softness * Z0));
  c.translation_weights = confidence * torch::sigmoid((Z0 - Z) / (softness * Z0));
}

}  // namespace

FrameResult Odometry::step(const dataset::StereoSequence& sequence) {
  FrameResult result;
  result.index = index_ + 1;
  source_->set_warm_start(T_next_cur_);
  FramePair pair = source_->pair(sequence, index_, result.timings);

  Stopwatch watch;
  const int64_t n_f = pair.forward.points.size(1), n_b = pair.backward.points.size(1);
  result.correspondences = n_f + n_b;
  result.weight_mass = pair.weight_mass;
  result.flow_consistent_forward = pair.flow_consistent_forward;
  result.flow_consistent_backward = pair.flow_consistent_backward;

  // The confidence-only problem (the covariance's noise model and the residual's weights).
  PnpProblem confidence_problem;
  if (n_f > 0) confidence_problem.forward = pair.forward;
  if (n_b > 0) confidence_problem.backward = pair.backward;

  const Eigen::Matrix3d R_prev = T_next_cur_.linear();
  const Eigen::Vector3d t_prev = T_next_cur_.translation();
  const auto R_init = to_tensor(R_prev);
  const auto t_init = torch::tensor({t_prev.x(), t_prev.y(), t_prev.z()}, torch::kFloat64).view({1, 3});

  const bool enough = result.correspondences >= options_.solver.min_correspondences;
  // The problem the odometry's own solver gets: the learned weights, or the depth split of the
  // confidence when the source has no translation weights.
  PnpProblem problem = confidence_problem;
  if (enough) {
    const bool learned_split = problem.forward.defined() ? problem.forward.translation_weights.defined()
                                                         : problem.backward.translation_weights.defined();
    if (options_.solver.mode == PnpMode::kDecoupled && !learned_split) {
      std::vector<torch::Tensor> depths;
      if (problem.forward.defined()) depths.push_back(problem.forward.points.select(2, 2).flatten());
      if (problem.backward.defined()) depths.push_back(problem.backward.points.select(2, 2).flatten());
      const double Z0 = torch::cat(depths).median().item<double>();
      if (problem.forward.defined()) split_by_depth(problem.forward, Z0, options_.depth_split_softness);
      if (problem.backward.defined()) split_by_depth(problem.backward, Z0, options_.depth_split_softness);
    }
  }

  torch::NoGradGuard no_grad;
  torch::Tensor R = R_init, t = t_init;
  std::optional<double> residual;  // of (R, t), once the warm-start check has measured it
  if (pair.R_next_cur.defined()) {
    // The source solved (an exported model, warm-started from T_next_cur_ above).
    result.solver_valid = pair.solution_valid;
    R = pair.R_next_cur;
    t = pair.t_next_cur;
  } else if (enough) {
    const auto solution = solver_->forward(problem, R_init, t_init);
    result.solver_valid = solution.valid.item<bool>();
    R = solution.R_next_cur;
    t = solution.t_next_cur;
  }
  if (options_.check_warm_start && enough && T_next_cur_.matrix() != Eigen::Matrix4d::Identity()) {
    // A wrong motion must not seed every later frame. Session 34: after one pair whose backward
    // flow was off by 8 px, 12 frames in a row came out more than 5 degrees wrong from flow no
    // worse than elsewhere, each warm-started from the one before. The solve from the identity,
    // on the same correspondences and weights, wins when its residual is lower.
    const auto cold = solver_->forward(problem, to_tensor(Eigen::Matrix3d::Identity()),
                                       torch::zeros({1, 3}, torch::kFloat64));
    if (result.solver_valid) residual = mean_angular_residual(confidence_problem, R, t);
    if (cold.valid.item<bool>()) {
      const double cold_residual = mean_angular_residual(confidence_problem, cold.R_next_cur, cold.t_next_cur);
      if (!residual || cold_residual < *residual) {
        R = cold.R_next_cur;
        t = cold.t_next_cur;
        residual = cold_residual;
        result.solver_valid = true;
        result.warm_start_replaced = true;
      }
    }
  }
  result.timings.emplace_back("solve", watch.elapsed_s());

  // One copy to the host for the pose and one for the covariance: element by element, each
  // `item()` would wait for the GPU again.
  Eigen::Isometry3d T_next_cur = Eigen::Isometry3d::Identity();
  const auto R_host = R.to(torch::kCPU, torch::kFloat64).contiguous();
  const auto t_host = t.to(torch::kCPU, torch::kFloat64).contiguous();
  const auto R_acc = R_host.accessor<double, 3>();
  const auto t_acc = t_host.accessor<double, 2>();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T_next_cur.linear()(r, c) = R_acc[0][r][c];
    T_next_cur.translation()(r) = t_acc[0][r];
  }
  const bool finite = T_next_cur.matrix().allFinite();
  // Session 35: on held-out EuRoC-layout sequences the frames whose solve was off by 0.1-0.6 m had
  // under 1 % consistent flow, where the median frame has 99 %. NaN compares false: not gated.
  const bool flow_inconsistent = result.flow_consistent_forward < options_.min_flow_consistency ||
                                 result.flow_consistent_backward < options_.min_flow_consistency;
  result.healthy = result.solver_valid && finite && result.weight_mass >= options_.min_weight_mass && !flow_inconsistent;
  if (result.healthy) {
    watch.restart();
    // value_or would evaluate its argument, the residual's host syncs, even when it is known.
    result.residual_px = (residual ? *residual : mean_angular_residual(confidence_problem, R, t)) * sequence.camera().fx;
    if (options_.covariance) {
      const auto cov = pose_covariance(confidence_problem, R, t);
      result.covariance_valid = cov.valid.item<bool>();
      const auto C_host = cov.covariance[0].to(torch::kCPU, torch::kFloat64).contiguous();
      const auto C = C_host.accessor<double, 2>();
      for (int r = 0; r < 6; ++r)
        for (int c = 0; c < 6; ++c) result.covariance(r, c) = C[r][c];
    }
    result.timings.emplace_back("health", watch.elapsed_s());
    T_next_cur_ = T_next_cur;
  }
  // Unhealthy: constant velocity, the previous motion again.
  result.T_next_cur = T_next_cur_;
  T_w_c_ = T_w_c_ * T_next_cur_.inverse();
  result.T_w_c = T_w_c_;
  index_ = result.index;
  last_pair_ = std::move(pair);
  return result;
}

}  // namespace sfvo::pipeline
