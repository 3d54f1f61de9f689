#include "sfvo/solver/pnp.h"

#include <limits>

#include "sfvo/geometry/so3.h"
#include "sfvo/solver/fused_pnp.h"
#include "sfvo/solver/procrustes.h"

namespace sfvo {
namespace {

// Norms below this are treated as zero vectors (their weight is zero by then anyway).
constexpr double kMaxPointNorm = 1e6;  // metres
constexpr double kTinyNorm = 1e-12;

torch::Tensor safe_normalize(const torch::Tensor& v) {
  const auto norm = v.norm(2, -1, true);
  const auto ok = norm > kTinyNorm;
  return torch::where(ok, v / torch::where(ok, norm, torch::ones_like(norm)), torch::zeros_like(v));
}

// One direction after sanitisation: non-finite or masked entries have zero weight and harmless
// values, plus what the translation step needs, which does not change across iterations.
struct Direction {
  torch::Tensor points;               // [B, N, 3]
  torch::Tensor bearings;             // [B, N, 3], unit
  torch::Tensor rotation_weights;     // [B, N]
  torch::Tensor translation_weights;  // [B, N]
  torch::Tensor a;                    // [B, N, 3], the Wahba reference vectors
  torch::Tensor S;                    // [B, 3, 3] = sum w^t (I - b b^T)
  torch::Tensor m;                    // [B, 3]    = sum w^t X
  torch::Tensor T;                    // [B, 3, 9]: sum w^t b (b^T R X) = T vec(R) (forward; backward with R^T)
  torch::Tensor count;                // [B], correspondences with positive weight
};

void check_correspondences(const Correspondences& c, const char* name, int64_t batch, const torch::TensorOptions& like,
                           bool coupled) {
  auto check_tensor = [&](const torch::Tensor& t, const std::string& field, std::vector<int64_t> shape) {
    TORCH_CHECK(t.defined(), "PnpSolver: ", name, ".", field, " is undefined");
    TORCH_CHECK(t.sizes() == torch::IntArrayRef(shape), "PnpSolver: expected ", name, ".", field, " of shape ",
                torch::IntArrayRef(shape), ", got ", t.sizes());
    TORCH_CHECK(t.device() == like.device(), "PnpSolver: expected ", name, ".", field, " on ", like.device(), ", got ",
                t.device());
    if (field != "mask") {
      TORCH_CHECK(t.scalar_type() == like.dtype(), "PnpSolver: expected ", name, ".", field, " of dtype ",
                  like.dtype(), ", got ", t.scalar_type());
    } else {
      TORCH_CHECK(t.scalar_type() == torch::kBool, "PnpSolver: expected ", name, ".mask of dtype bool, got ",
                  t.scalar_type());
    }
  };
  TORCH_CHECK(c.points.dim() == 3 && c.points.size(0) == batch && c.points.size(2) == 3, "PnpSolver: expected ", name,
              ".points of shape [", batch, ", N, 3], got ", c.points.sizes());
  const int64_t n = c.points.size(1);
  check_tensor(c.points, "points", {batch, n, 3});
  check_tensor(c.bearings, "bearings", {batch, n, 3});
  check_tensor(c.rotation_weights, "rotation_weights", {batch, n});
  if (coupled) {
    TORCH_CHECK(!c.translation_weights.defined() || c.translation_weights.is_same(c.rotation_weights),
                "PnpSolver: coupled mode uses one weight per correspondence (", name,
                ".rotation_weights); expected translation_weights undefined, got a separate tensor");
  } else {
    check_tensor(c.translation_weights, "translation_weights", {batch, n});
  }
  if (c.mask.defined()) check_tensor(c.mask, "mask", {batch, n});
}

Direction prepare(const Correspondences& c, bool forward, bool coupled) {
  const int64_t B = c.points.size(0), N = c.points.size(1);
  // Replace non-finite entries before any arithmetic: even a masked-out NaN would turn into NaN
  // gradients in the ops that precede the mask.
  const auto w_t_raw = coupled ? c.rotation_weights : c.translation_weights;
  // Points beyond kMaxPointNorm count as non-finite: their squares and sums would overflow float32
  // in the normal equations (and no depth that far carries a usable translation constraint).
  auto ok = torch::isfinite(c.points).all(-1) & (c.points.abs().amax(-1) < kMaxPointNorm) &
            torch::isfinite(c.bearings).all(-1) & torch::isfinite(c.rotation_weights) & torch::isfinite(w_t_raw);
  if (c.mask.defined()) ok = ok & c.mask;
  auto unit_z = torch::zeros_like(c.bearings);
  unit_z.select(-1, 2).fill_(1.0);  // on the device: no host-to-device copy (CUDA graph capture)
  const auto zero = torch::zeros_like(c.rotation_weights);
  const auto points = torch::where(ok.unsqueeze(-1), c.points, torch::zeros_like(c.points));
  const auto bearings = torch::where(ok.unsqueeze(-1), c.bearings, unit_z);
  const auto w_r_in = torch::where(ok, c.rotation_weights, zero);
  const auto w_t_in = torch::where(ok, w_t_raw, zero);
  const auto bearing_norm = bearings.norm(2, -1);  // [B, N]
  ok = ok & (bearing_norm > kTinyNorm);
  const auto ok3 = ok.unsqueeze(-1);

  Direction d;
  d.points = points;
  d.bearings = torch::where(ok3, bearings / torch::where(ok, bearing_norm, torch::ones_like(bearing_norm)).unsqueeze(-1), unit_z);
  d.rotation_weights = torch::where(ok & (w_r_in > 0), w_r_in, zero);
  d.translation_weights = torch::where(ok & (w_t_in > 0), w_t_in, zero);
  d.a = forward ? safe_normalize(d.points) : d.bearings;

  const auto wb = d.bearings * d.translation_weights.unsqueeze(-1);  // [B, N, 3]
  const auto eye = torch::eye(3, c.points.options());
  d.S = d.translation_weights.sum(1).view({B, 1, 1}) * eye - torch::bmm(wb.transpose(1, 2), d.bearings);
  d.m = (d.points * d.translation_weights.unsqueeze(-1)).sum(1);
  // Forward: b^T R X = <vec(b X^T), vec(R)>; backward: b^T R^T X = <vec(X b^T), vec(R)>.
  const auto outer = forward ? d.bearings.unsqueeze(-1) * d.points.unsqueeze(-2)
                             : d.points.unsqueeze(-1) * d.bearings.unsqueeze(-2);  // [B, N, 3, 3]
  d.T = torch::bmm(wb.transpose(1, 2), outer.reshape({B, N, 9}));
  d.count = ((d.rotation_weights > 0) | (d.translation_weights > 0)).sum(1);
  return d;
}

torch::Tensor matrix_trace(const torch::Tensor& A) { return A.diagonal(0, -2, -1).sum(-1); }

// Solves A x = r for symmetric positive semi-definite 3x3 A through the adjugate: no LAPACK call
// (and no host synchronisation on CUDA), differentiable, and finite for singular A. The system is
// first divided by its mean eigenvalue so that det is relative (at most 1) whatever the weights'
// scale: an absolute threshold on det flags nothing in float32, where det of a tiny A is 0 or
// denormal and 1/det overflows the backward pass. Returns det(A / mean eigenvalue) in *relative_det
// (0 where singular) for the caller's conditioning test.
torch::Tensor solve_3x3(const torch::Tensor& A, const torch::Tensor& r, torch::Tensor* relative_det) {
  constexpr double kSingularRelativeDet = 1e-30;
  const auto scale = matrix_trace(A) / 3.0;  // [B]
  const auto scale_safe = torch::where((scale > 0) & torch::isfinite(scale), scale, torch::ones_like(scale));
  const auto A_unit = A / scale_safe.view({-1, 1, 1});
  const auto r_unit = r / scale_safe.unsqueeze(1);
  const auto r0 = A_unit.select(1, 0), r1 = A_unit.select(1, 1), r2 = A_unit.select(1, 2);  // rows, [B, 3]
  const auto c0 = torch::cross(r1, r2, 1), c1 = torch::cross(r2, r0, 1), c2 = torch::cross(r0, r1, 1);
  const auto det = (r0 * c0).sum(1);  // [B]
  const auto singular = ~(det.abs() > kSingularRelativeDet);  // NaN counts as singular
  const auto det_safe = torch::where(singular, torch::ones_like(det), det);
  // inv(A) has columns c0, c1, c2 over det.
  const auto x = (c0 * r_unit.select(1, 0).unsqueeze(1) + c1 * r_unit.select(1, 1).unsqueeze(1) +
                  c2 * r_unit.select(1, 2).unsqueeze(1)) /
                 det_safe.unsqueeze(1);
  *relative_det = torch::where(singular, torch::zeros_like(det), det);
  return torch::where(singular.unsqueeze(1), torch::zeros_like(x), x);
}

struct TranslationStep {
  torch::Tensor t;        // [B, 3]
  torch::Tensor healthy;  // [B] bool, the system was well conditioned
};

TranslationStep solve_translation(const Direction* fwd, const Direction* bwd, const torch::Tensor& R,
                                  const PnpOptions& options) {
  const int64_t B = R.size(0);
  const auto vec_R = R.reshape({B, 9, 1});
  torch::Tensor A, r;
  if (fwd != nullptr) {
    A = fwd->S;
    r = -(torch::bmm(R, fwd->m.unsqueeze(-1)) - torch::bmm(fwd->T, vec_R)).squeeze(-1);
  }
  if (bwd != nullptr) {
    const auto A_b = torch::bmm(torch::bmm(R, bwd->S), R.transpose(1, 2));
    const auto r_b = bwd->m - torch::bmm(R, torch::bmm(bwd->T, vec_R)).squeeze(-1);
    A = A.defined() ? A + A_b : A_b;
    r = r.defined() ? r + r_b : r_b;
  }
  const auto scale = matrix_trace(A) / 3.0;  // [B], mean eigenvalue (A is PSD)
  const auto eye = torch::eye(3, R.options());
  const auto damped = A + (options.relative_damping * scale + 1e-30).view({B, 1, 1}) * eye;
  torch::Tensor relative_det;
  auto t = solve_3x3(damped, r, &relative_det);
  const auto healthy = (scale > 0) & (relative_det > options.condition_tolerance);
  return TranslationStep{t, healthy};
}

void check_init_argument(const torch::Tensor& value, const std::vector<int64_t>& shape, const torch::TensorOptions& like,
                         const char* name) {
  if (!value.defined()) return;
  TORCH_CHECK(value.sizes() == torch::IntArrayRef(shape), "PnpSolver: expected ", name, " of shape ",
              torch::IntArrayRef(shape), ", got ", value.sizes());
  TORCH_CHECK(value.device() == like.device() && value.scalar_type() == like.dtype(), "PnpSolver: expected ", name,
              " as ", like.dtype(), " on ", like.device(), ", got ", value.scalar_type(), " on ", value.device());
}

torch::Tensor check_init(const torch::Tensor& value, std::vector<int64_t> shape, const torch::Tensor& identity,
                         const torch::TensorOptions& like, const char* name) {
  if (!value.defined()) return identity;
  check_init_argument(value, shape, like, name);
  // A non-finite warm start would poison every iteration: fall back to identity for that problem.
  const auto finite = torch::isfinite(value).flatten(1).all(1).view(shape.size() == 3 ? std::vector<int64_t>{-1, 1, 1}
                                                                                        : std::vector<int64_t>{-1, 1});
  return torch::where(finite, value, identity);
}

// Gauss-Newton on the object-space residuals P (R X + t) (forward) and P R^T (X - t) (backward)
// with one weight per correspondence; the left update R <- exp(dphi) R, t <- t + dt.
struct GaussNewtonStep {
  torch::Tensor R, t, healthy;
};

GaussNewtonStep coupled_step(const Direction* fwd, const Direction* bwd, const torch::Tensor& R, const torch::Tensor& t,
                             const PnpOptions& options) {
  const int64_t B = R.size(0);
  const auto eye = torch::eye(3, R.options());
  auto JtJ = torch::zeros({B, 6, 6}, R.options());
  auto Jtr = torch::zeros({B, 6}, R.options());
  auto accumulate = [&](const torch::Tensor& J, const torch::Tensor& residual, const torch::Tensor& w) {
    const int64_t N = J.size(1);
    const auto Jw = (J * w.view({B, N, 1, 1})).reshape({B, N * 3, 6});
    JtJ = JtJ + torch::bmm(Jw.transpose(1, 2), J.reshape({B, N * 3, 6}));
    Jtr = Jtr + torch::bmm(Jw.transpose(1, 2), residual.reshape({B, N * 3, 1})).squeeze(-1);
  };
  auto projector = [&](const Direction& d) {  // [B, N, 3, 3]
    return eye - d.bearings.unsqueeze(-1) * d.bearings.unsqueeze(-2);
  };
  if (fwd != nullptr) {
    const auto RX = torch::bmm(fwd->points, R.transpose(1, 2));  // [B, N, 3]
    const auto P = projector(*fwd);
    const auto residual = torch::matmul(P, (RX + t.unsqueeze(1)).unsqueeze(-1)).squeeze(-1);
    const auto J = torch::cat({-torch::matmul(P, hat(RX)), P}, -1);  // [B, N, 3, 6]
    accumulate(J, residual, fwd->rotation_weights);
  }
  if (bwd != nullptr) {
    const auto Z = bwd->points - t.unsqueeze(1);                                     // [B, N, 3]
    const auto PRt = torch::matmul(projector(*bwd), R.transpose(1, 2).unsqueeze(1));  // [B, N, 3, 3]
    const auto residual = torch::matmul(PRt, Z.unsqueeze(-1)).squeeze(-1);
    const auto J = torch::cat({torch::matmul(PRt, hat(Z)), -PRt}, -1);
    accumulate(J, residual, bwd->rotation_weights);
  }
  const auto scale = matrix_trace(JtJ) / 6.0;
  const auto damped = JtJ + (1e-6 * scale + 1e-30).view({B, 1, 1}) * torch::eye(6, R.options());
  const auto [L, info] = torch::linalg_cholesky_ex(damped);
  const auto factored = info == 0;
  const auto L_safe = torch::where(factored.view({B, 1, 1}), L, torch::eye(6, R.options()).expand({B, 6, 6}));
  auto delta = torch::cholesky_solve(-Jtr.unsqueeze(-1), L_safe).squeeze(-1);  // [B, 6]
  delta = torch::where(factored.unsqueeze(1), delta, torch::zeros_like(delta));
  // Conditioning from the Cholesky diagonal: (min L_ii / max L_ii)^2 approximates the eigenvalue
  // ratio. Rotation and translation blocks differ in units (their ratio grows with depth^2), so
  // the bound is the square of the translation step's.
  const auto diag = L_safe.diagonal(0, 1, 2);
  const auto ratio = (diag.amin(1) / diag.amax(1).clamp_min(1e-300)).pow(2);
  const auto healthy = factored & (scale > 0) & (ratio > options.condition_tolerance * options.condition_tolerance);
  const auto R_new = torch::bmm(so3_exp(delta.narrow(1, 0, 3)), R);
  const auto t_new = t + delta.narrow(1, 3, 3);
  return GaussNewtonStep{R_new, t_new, healthy};
}

}  // namespace

PnpSolverImpl::PnpSolverImpl(const PnpOptions& options) : options_(options) { options_.validate(); }

// Both updates are invariant to a common scale of each kind of weight (Wahba's rotation to w^r,
// the translation's normal equations to w^t), but float32 is not: a confidence head whose sigmoid
// saturates gives weights of 1e-20 and below, whose products in H, A and det(A) leave float32's
// normal range and whose backward pass overflows (issue 8). Dividing each kind by its largest usable
// value over both directions of a problem keeps the arithmetic at unit scale. The divisor is
// detached: by that invariance the gradient is the same with or without it.
torch::Tensor usable_weights(const Correspondences& c, const torch::Tensor& w) {
  auto usable = torch::isfinite(w) & (w > 0);
  if (c.mask.defined()) usable = usable & c.mask;
  return torch::where(usable, w, torch::zeros_like(w)).detach();
}

torch::Tensor largest_weight(const PnpProblem& problem, bool translation) {
  torch::Tensor largest;
  for (const auto* c : {&problem.forward, &problem.backward}) {
    if (!c->defined()) continue;
    const auto& w = translation ? c->translation_weights : c->rotation_weights;
    const auto m = usable_weights(*c, w).amax(1);  // [B]
    largest = largest.defined() ? torch::maximum(largest, m) : m;
  }
  return largest;
}

// Weights below this, relative to nothing, carry no information (a float32 sigmoid there is a few
// ulps above 0) and their normalised gradients would overflow: a problem whose largest weight of a
// kind is smaller counts as having none of that kind.
constexpr double kNegligibleWeight = 1e-30;

torch::Tensor divide_by(const torch::Tensor& w, const torch::Tensor& largest) {
  const auto negligible = largest < kNegligibleWeight;
  const auto divisor = torch::where(negligible, torch::ones_like(largest), largest).unsqueeze(1);  // [B, 1]
  return torch::where(negligible.unsqueeze(1), torch::zeros_like(w), w / divisor);
}

PnpProblem with_unit_weight_scale(const PnpProblem& problem, bool coupled) {
  PnpProblem scaled = problem;
  const auto largest_r = largest_weight(problem, false);
  const auto largest_t = coupled ? torch::Tensor() : largest_weight(problem, true);
  for (auto* c : {&scaled.forward, &scaled.backward}) {
    if (!c->defined()) continue;
    const bool shared = c->translation_weights.defined() && c->translation_weights.is_same(c->rotation_weights);
    c->rotation_weights = divide_by(c->rotation_weights, largest_r);
    if (coupled) {
      if (shared) c->translation_weights = c->rotation_weights;
    } else {
      c->translation_weights = divide_by(c->translation_weights, largest_t);
    }
  }
  return scaled;
}

bool PnpSolverImpl::use_fused_solve(const PnpProblem& problem, const torch::Tensor& R_init,
                                    const torch::Tensor& t_init) const {
  // auto takes the kernel on CUDA only, where it is 30 times faster than the tensor path (one launch
  // instead of K SVDs that each synchronise). On the CPU the solve is milliseconds of a frame of
  // seconds, and the tensor path keeps inference equal to the traced model's (PnpImplementation).
  const auto& first = problem.forward.defined() ? problem.forward : problem.backward;
  const bool requested = options_.implementation == PnpImplementation::kFused ||
                         (options_.implementation == PnpImplementation::kAuto && first.points.defined() &&
                          first.points.is_cuda());
  return requested && options_.mode == PnpMode::kDecoupled && !options_.record_history &&
         fused_solver_applies(problem, R_init, t_init);
}

PnpSolution PnpSolverImpl::forward(const PnpProblem& input, const torch::Tensor& R_init, const torch::Tensor& t_init) {
  TORCH_CHECK(input.forward.defined() || input.backward.defined(),
              "PnpSolver: expected forward or backward correspondences, got neither");
  const auto& first = input.forward.defined() ? input.forward : input.backward;
  TORCH_CHECK(first.points.defined() && first.points.dim() == 3, "PnpSolver: expected points [B, N, 3], got ",
              first.points.sizes());
  TORCH_CHECK(first.points.is_floating_point(), "PnpSolver: expected floating point points, got ",
              first.points.scalar_type());
  const int64_t B = first.points.size(0);
  const auto options = first.points.options();
  const bool coupled = options_.mode == PnpMode::kCoupled;
  if (input.forward.defined()) check_correspondences(input.forward, "forward", B, options, coupled);
  if (input.backward.defined()) check_correspondences(input.backward, "backward", B, options, coupled);
  const PnpProblem problem = with_unit_weight_scale(input, coupled);
  if (use_fused_solve(problem, R_init, t_init)) {
    check_init_argument(R_init, {B, 3, 3}, options, "R_init");
    check_init_argument(t_init, {B, 3}, options, "t_init");
    return solve_fused(problem, R_init, t_init, options_);
  }

  Direction fwd_storage, bwd_storage;
  const Direction* fwd = nullptr;
  const Direction* bwd = nullptr;
  torch::Tensor count = torch::zeros({B}, options.dtype(torch::kLong));
  if (problem.forward.defined()) {
    fwd_storage = prepare(problem.forward, true, coupled);
    fwd = &fwd_storage;
    count = count + fwd->count;
  }
  if (problem.backward.defined()) {
    bwd_storage = prepare(problem.backward, false, coupled);
    bwd = &bwd_storage;
    count = count + bwd->count;
  }

  const auto R_identity = torch::eye(3, options).expand({B, 3, 3}).contiguous();
  const auto R_start = check_init(R_init, {B, 3, 3}, R_identity, options, "R_init");
  const auto t_start = check_init(t_init, {B, 3}, torch::zeros({B, 3}, options), options, "t_init");

  PnpSolution solution;
  torch::Tensor R = R_start, t = t_start;
  torch::Tensor healthy = torch::ones({B}, options.dtype(torch::kBool));
  torch::Tensor failed = torch::zeros({B}, options.dtype(torch::kBool));
  for (int k = 0; k < options_.iterations; ++k) {
    if (coupled) {
      auto step = coupled_step(fwd, bwd, R, t, options_);
      R = step.R;
      t = step.t;
      healthy = step.healthy;
    } else {
      auto H = torch::zeros({B, 3, 3}, options);
      if (fwd != nullptr) {
        const auto X_hat = torch::bmm(fwd->points, R.transpose(1, 2)) + t.unsqueeze(1);  // [B, N, 3]
        const auto along = (fwd->bearings * X_hat).sum(-1, true) * fwd->bearings;      // on the ray, same depth
        const auto c = safe_normalize(along - t.unsqueeze(1));
        H = H + torch::bmm((c * fwd->rotation_weights.unsqueeze(-1)).transpose(1, 2), fwd->a);
      }
      if (bwd != nullptr) {
        const auto c = safe_normalize(bwd->points - t.unsqueeze(1));
        H = H + torch::bmm((c * bwd->rotation_weights.unsqueeze(-1)).transpose(1, 2), bwd->a);
      }
      // The quaternion's many small kernels cost more than the SVD's synchronisation unless the whole
      // solve is captured as a CUDA graph (H100, B = 1: 2.9 against 1.4 ms per iteration; 0.53 as
      // a graph), so auto keeps the SVD and graph capture asks for the quaternion.
      const bool sync_free = options_.wahba == WahbaMethod::kQuaternion;
      const auto rotation = sync_free ? procrustes_rotation_quaternion(H) : procrustes_rotation(H);
      R = rotation.R;
      const auto& s = rotation.singular_values;  // [B, 3]
      const auto rotation_ok = (s.select(1, 0) > 0) & (s.select(1, 1) > options_.rank_tolerance * s.select(1, 0));
      const auto translation = solve_translation(fwd, bwd, R, options_);
      t = translation.t;
      healthy = rotation_ok & translation.healthy;
    }
    // A problem whose iterate turned non-finite (overflowing depths, say) restarts from the warm
    // start and stays invalid, so that no NaN reaches the next iteration's SVD or the gradients.
    const auto step_finite = torch::isfinite(R).flatten(1).all(1) & torch::isfinite(t).all(1);  // [B]
    failed = failed | ~step_finite;
    R = torch::where(failed.view({B, 1, 1}), R_start, R);
    t = torch::where(failed.view({B, 1}), t_start, t);
    if (options_.record_history) solution.history.emplace_back(R, t);
  }
  healthy = healthy & ~failed;

  const auto finite = torch::isfinite(R).flatten(1).all(1) & torch::isfinite(t).all(1);
  solution.valid = healthy & finite & (count >= options_.min_correspondences);
  // Invalid problems return the warm start; masking with where (not a product) keeps NaN out of
  // both the values and the gradients.
  solution.R_next_cur = torch::where(solution.valid.view({B, 1, 1}), R, R_start);
  solution.t_next_cur = torch::where(solution.valid.view({B, 1}), t, t_start);
  return solution;
}

}  // namespace sfvo
