#include "sfvo/solver/pose_covariance.h"

#include "sfvo/geometry/so3.h"

namespace sfvo {
namespace {

struct Accumulator {
  torch::Tensor H;           // [B, 6, 6]
  torch::Tensor sum_wr2;     // [B]
  torch::Tensor count;       // [B], correspondences with positive weight
};

// Sanitised weights, points and unit bearings of one direction: masked or non-finite entries get
// weight 0 and harmless values.
struct Clean {
  torch::Tensor points, bearings, weights;
};

Clean clean(const Correspondences& c) {
  TORCH_CHECK(c.points.dim() == 3 && c.points.size(2) == 3, "pose_covariance: expected points [B, N, 3], got ",
              c.points.sizes());
  TORCH_CHECK(c.bearings.sizes() == c.points.sizes(), "pose_covariance: expected bearings of shape ",
              c.points.sizes(), ", got ", c.bearings.sizes());
  TORCH_CHECK(c.rotation_weights.dim() == 2 && c.rotation_weights.size(0) == c.points.size(0) &&
                  c.rotation_weights.size(1) == c.points.size(1),
              "pose_covariance: expected rotation_weights [B, N], got ", c.rotation_weights.sizes());
  const auto norm = c.bearings.norm(2, -1);
  auto ok = torch::isfinite(c.points).all(-1) & torch::isfinite(c.bearings).all(-1) &
            torch::isfinite(c.rotation_weights) & (norm > 1e-12) & (c.rotation_weights > 0);
  if (c.mask.defined()) ok = ok & c.mask;
  Clean out;
  out.points = torch::where(ok.unsqueeze(-1), c.points, torch::zeros_like(c.points));
  out.bearings = torch::where(ok.unsqueeze(-1), c.bearings / torch::where(ok, norm, torch::ones_like(norm)).unsqueeze(-1),
                              torch::zeros_like(c.bearings));
  out.weights = torch::where(ok, c.rotation_weights, torch::zeros_like(c.rotation_weights));
  return out;
}

void accumulate(Accumulator& acc, const torch::Tensor& J, const torch::Tensor& residual, const torch::Tensor& w) {
  const int64_t B = J.size(0), N = J.size(1);
  const auto Jw = (J * w.view({B, N, 1, 1})).reshape({B, N * 3, 6});
  acc.H = acc.H + torch::bmm(Jw.transpose(1, 2), J.reshape({B, N * 3, 6}));
  acc.sum_wr2 = acc.sum_wr2 + (w * residual.pow(2).sum(-1)).sum(1);
  acc.count = acc.count + (w > 0).sum(1).to(acc.count.scalar_type());
}

}  // namespace

PoseCovariance pose_covariance(const PnpProblem& problem, const torch::Tensor& R, const torch::Tensor& t) {
  torch::NoGradGuard no_grad;
  TORCH_CHECK(problem.forward.defined() || problem.backward.defined(),
              "pose_covariance: expected forward or backward correspondences, got neither");
  TORCH_CHECK(R.dim() == 3 && R.size(1) == 3 && R.size(2) == 3, "pose_covariance: expected R [B, 3, 3], got ", R.sizes());
  const int64_t B = R.size(0);
  TORCH_CHECK(t.dim() == 2 && t.size(0) == B && t.size(1) == 3, "pose_covariance: expected t [", B, ", 3], got ",
              t.sizes());
  const auto options = R.options();
  const auto eye = torch::eye(3, options);
  Accumulator acc{torch::zeros({B, 6, 6}, options), torch::zeros({B}, options), torch::zeros({B}, options)};
  if (problem.forward.defined()) {
    const auto c = clean(problem.forward);
    const auto P = eye - c.bearings.unsqueeze(-1) * c.bearings.unsqueeze(-2);  // [B, N, 3, 3]
    const auto RX = torch::bmm(c.points, R.transpose(1, 2));                     // [B, N, 3]
    const auto residual = torch::matmul(P, (RX + t.unsqueeze(1)).unsqueeze(-1)).squeeze(-1);
    const auto J = torch::cat({-torch::matmul(P, hat(RX)), P}, -1);  // [B, N, 3, 6]
    accumulate(acc, J, residual, c.weights);
  }
  if (problem.backward.defined()) {
    const auto c = clean(problem.backward);
    const auto P = eye - c.bearings.unsqueeze(-1) * c.bearings.unsqueeze(-2);
    const auto Z = c.points - t.unsqueeze(1);                                  // [B, N, 3]
    const auto PRt = torch::matmul(P, R.transpose(1, 2).unsqueeze(1));          // [B, N, 3, 3]
    const auto residual = torch::matmul(PRt, Z.unsqueeze(-1)).squeeze(-1);
    const auto J = torch::cat({torch::matmul(PRt, hat(Z)), -PRt}, -1);
    accumulate(acc, J, residual, c.weights);
  }
  // Each residual has two degrees of freedom; six go to the pose.
  const auto dof = 2.0 * acc.count - 6.0;
  PoseCovariance out;
  out.residual_variance = torch::where(dof > 0, acc.sum_wr2 / dof.clamp_min(1.0), torch::zeros_like(dof));
  const auto [L, info] = torch::linalg_cholesky_ex(acc.H);
  const auto factored = (info == 0) & (dof > 0) & torch::isfinite(acc.H).flatten(1).all(1);
  const auto L_safe = torch::where(factored.view({B, 1, 1}), L, torch::eye(6, options).expand({B, 6, 6}));
  const auto H_inv = torch::cholesky_inverse(L_safe);
  auto covariance = H_inv * out.residual_variance.view({B, 1, 1});
  out.valid = factored & torch::isfinite(covariance).flatten(1).all(1);
  out.covariance = torch::where(out.valid.view({B, 1, 1}), covariance, torch::zeros_like(covariance));
  return out;
}

}  // namespace sfvo
