#pragma once

// Synthetic bidirectional PnP problems with known motion, built from the geometry library alone:
// the solver tests, the benchmark and the demo use them.

#include <torch/torch.h>

#include "sfvo/geometry/projection.h"
#include "sfvo/geometry/so3.h"
#include "sfvo/solver/pnp.h"

namespace sfvo {

/// A batch of problems and the motion that generated them.
struct SyntheticProblem {
  PnpProblem problem;
  torch::Tensor R_true;  // [B, 3, 3]
  torch::Tensor t_true;  // [B, 3]
};

/// What to generate: B problems of N correspondences per direction, motions up to the given
/// angle and translation, points between the depths (uniform in inverse depth).
struct SyntheticSpec {
  int64_t batch = 4;
  int64_t points = 200;  // per direction
  double max_angle_deg = 30.0;
  double max_translation_m = 2.0;
  double min_depth_m = 1.0;
  double max_depth_m = 80.0;
  torch::Dtype dtype = torch::kFloat64;
};

inline torch::Tensor random_rotations(int64_t batch, double max_angle_deg, const torch::TensorOptions& options) {
  auto axis = torch::randn({batch, 3}, options);
  axis = axis / axis.norm(2, 1, true);
  const auto angle = torch::rand({batch, 1}, options) * (max_angle_deg * M_PI / 180.0);
  return so3_exp(axis * angle);
}

inline torch::Tensor random_translations(int64_t batch, double max_norm, const torch::TensorOptions& options) {
  auto direction = torch::randn({batch, 3}, options);
  direction = direction / direction.norm(2, 1, true);
  return direction * torch::rand({batch, 1}, options) * max_norm;
}

// Points of one camera: random pixels of a 640x480 view at depths drawn uniformly in inverse
// depth between min and max (as in driving scenes: many far points, some near).
inline torch::Tensor random_points(int64_t batch, int64_t n, const SyntheticSpec& spec, const torch::TensorOptions& options) {
  const auto x = (torch::rand({batch, n}, options) - 0.5) * (640.0 / 500.0);
  const auto y = (torch::rand({batch, n}, options) - 0.5) * (480.0 / 500.0);
  const auto inverse_depth = 1.0 / spec.max_depth_m + torch::rand({batch, n}, options) * (1.0 / spec.min_depth_m - 1.0 / spec.max_depth_m);
  const auto Z = 1.0 / inverse_depth;
  return torch::stack({x * Z, y * Z, Z}, -1);
}

inline torch::Tensor normalized(const torch::Tensor& v) { return v / v.norm(2, -1, true); }

// Weights of the kind the confidence head learns (paper §III-C): rotation weight rising with depth,
// translation weight falling, crossing at 15 m. Algorithm 1 needs this structure to converge over a
// wide depth range (docs/solver.md); noise-free data has the same solution under any weights.
inline void set_depth_structured_weights(Correspondences& c) {
  const auto Z = c.points.select(2, 2);
  c.rotation_weights = torch::sigmoid((Z - 15.0) / 3.0);
  c.translation_weights = torch::sigmoid((15.0 - Z) / 3.0);
}

inline SyntheticProblem make_problem(const SyntheticSpec& spec) {
  const auto options = torch::TensorOptions().dtype(spec.dtype);
  SyntheticProblem out;
  out.R_true = random_rotations(spec.batch, spec.max_angle_deg, options);
  out.t_true = random_translations(spec.batch, spec.max_translation_m, options);
  const auto ones = torch::ones({spec.batch, spec.points}, options);  // replaced below

  const auto X_cur = random_points(spec.batch, spec.points, spec, options);
  const auto X_cur_in_next = torch::bmm(X_cur, out.R_true.transpose(1, 2)) + out.t_true.unsqueeze(1);
  out.problem.forward = {X_cur, normalized(X_cur_in_next), ones, ones.clone(), {}};

  const auto X_next = random_points(spec.batch, spec.points, spec, options);
  const auto X_next_in_cur = torch::bmm(X_next - out.t_true.unsqueeze(1), out.R_true);  // R^T (X - t)
  out.problem.backward = {X_next, normalized(X_next_in_cur), ones.clone(), ones.clone(), {}};
  set_depth_structured_weights(out.problem.forward);
  set_depth_structured_weights(out.problem.backward);
  return out;
}

/// Adds Gaussian pixel noise (focal_px converts it to normalized coordinates) to every bearing and
/// moves a random fraction of them 20-60 px away (wrong matches, moving objects); their weights are
/// multiplied by outlier_weight (1 keeps them). Returns the outlier mask [B, N] of one direction.
inline torch::Tensor corrupt_observations(Correspondences& c, double noise_px, double outlier_fraction, double focal_px,
                                          double outlier_weight) {
  auto x = c.bearings.select(2, 0) / c.bearings.select(2, 2);
  auto y = c.bearings.select(2, 1) / c.bearings.select(2, 2);
  x = x + torch::randn_like(x) * (noise_px / focal_px);
  y = y + torch::randn_like(y) * (noise_px / focal_px);
  const auto outlier = torch::rand(x.sizes(), x.options()) < outlier_fraction;
  const auto angle = torch::rand_like(x) * (2 * M_PI);
  const auto shift = (20.0 + torch::rand_like(x) * 40.0) / focal_px;
  x = torch::where(outlier, x + shift * angle.cos(), x);
  y = torch::where(outlier, y + shift * angle.sin(), y);
  c.bearings = normalized(torch::stack({x, y, torch::ones_like(x)}, -1));
  const auto factor = torch::where(outlier, torch::full_like(x, outlier_weight), torch::ones_like(x));
  c.rotation_weights = c.rotation_weights * factor;
  if (c.translation_weights.defined()) c.translation_weights = c.translation_weights * factor;
  return outlier;
}

/// corrupt_observations on both directions, with outliers down-weighted to 0.01.
inline void add_observation_noise(PnpProblem& problem, double noise_px, double outlier_fraction, double focal_px) {
  corrupt_observations(problem.forward, noise_px, outlier_fraction, focal_px, 0.01);
  corrupt_observations(problem.backward, noise_px, outlier_fraction, focal_px, 0.01);
}

inline torch::Tensor rotation_error_deg(const torch::Tensor& R_est, const torch::Tensor& R_true) {
  return rotation_angle(torch::bmm(R_est.transpose(1, 2), R_true)) * (180.0 / M_PI);
}

inline torch::Tensor translation_error_m(const torch::Tensor& t_est, const torch::Tensor& t_true) {
  return (t_est - t_true).norm(2, 1);
}

}  // namespace sfvo
