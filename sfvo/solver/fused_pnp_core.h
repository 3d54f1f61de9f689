#pragma once

// The decoupled bidirectional PnP of PnpSolver (paper Alg. 1) as plain arithmetic on one problem
// at a time, shared by the CUDA kernels (one or several thread blocks per problem) and the host loop. It
// includes no LibTorch header so that nvcc compiles it alone. The arithmetic is PnpSolver's
// tensor path step for step (the same sanitisation, constants, updates and validity rules), in
// float64 whatever the input type.

#include <cmath>
#include <cstdint>

#if defined(__CUDACC__)
#define SFVO_HOST_DEVICE __host__ __device__
#else
#define SFVO_HOST_DEVICE
#endif

// Fully unrolled loops over the small matrices' indices keep them in registers on the GPU; with a
// runtime index they would live in local memory, and one thread's step of an iteration waits on
// it (the step is the serial part of the kernel).
#if defined(__CUDA_ARCH__)
#define SFVO_UNROLL _Pragma("unroll")
#else
#define SFVO_UNROLL
#endif

namespace sfvo::fused {

constexpr double kMaxPointNorm = 1e6;  // metres; farther points count as non-finite (overflow guard)
constexpr double kTinyNorm = 1e-12;    // shorter vectors are zero vectors

/// Raw views of one direction's contiguous tensors: points, bearings [B, N, 3]; weights, mask
/// [B, N]. translation_weights null: the rotation weights serve both; mask null: all entries.
template <typename T>
struct DirectionView {
  const T* points = nullptr;
  const T* bearings = nullptr;
  const T* rotation_weights = nullptr;
  const T* translation_weights = nullptr;
  const bool* mask = nullptr;
  int64_t n = 0;  ///< correspondences per problem; 0 when the direction is absent
};

struct Settings {
  int iterations = 20;
  int min_correspondences = 3;
  double relative_damping = 1e-9;
  double rank_tolerance = 1e-7;
  double condition_tolerance = 1e-6;
};

/// B problems: inputs, warm start (null: identity and zero) and outputs R [B, 3, 3], t [B, 3],
/// valid [B].
template <typename T>
struct ProblemView {
  DirectionView<T> forward;
  DirectionView<T> backward;
  const T* R_init = nullptr;
  const T* t_init = nullptr;
  T* R_out = nullptr;
  T* t_out = nullptr;
  bool* valid_out = nullptr;
  int64_t batch = 0;
  Settings settings;
};

SFVO_HOST_DEVICE inline bool is_finite(double x) {
#if defined(__CUDA_ARCH__)
  return isfinite(x);
#else
  return std::isfinite(x);
#endif
}

SFVO_HOST_DEVICE inline double square_root(double x) {
#if defined(__CUDA_ARCH__)
  return sqrt(x);
#else
  return std::sqrt(x);
#endif
}

SFVO_HOST_DEVICE inline double magnitude(double x) { return x < 0 ? -x : x; }

/// One sanitised correspondence: unit bearing, weights clamped to >= 0.
struct Sample {
  double p[3];
  double b[3];
  double wr;
  double wt;
};

/// Loads correspondence i of problem `problem`; false where it is ignored (masked, non-finite,
/// too far, a zero bearing) or carries no positive weight.
template <typename T>
SFVO_HOST_DEVICE inline bool load_sample(const DirectionView<T>& d, int64_t problem, int64_t i, Sample& s) {
  const int64_t k = problem * d.n + i;
  bool ok = d.mask == nullptr || d.mask[k];
  const double wr = static_cast<double>(d.rotation_weights[k]);
  const double wt = d.translation_weights != nullptr ? static_cast<double>(d.translation_weights[k]) : wr;
  ok = ok && is_finite(wr) && is_finite(wt);
  double largest = 0, bearing_sq = 0;
  for (int c = 0; c < 3; ++c) {
    s.p[c] = static_cast<double>(d.points[3 * k + c]);
    s.b[c] = static_cast<double>(d.bearings[3 * k + c]);
    ok = ok && is_finite(s.p[c]) && is_finite(s.b[c]);
    largest = magnitude(s.p[c]) > largest ? magnitude(s.p[c]) : largest;
    bearing_sq += s.b[c] * s.b[c];
  }
  const double bearing_norm = square_root(bearing_sq);
  ok = ok && largest < kMaxPointNorm && bearing_norm > kTinyNorm;
  if (!ok) return false;
  const double inverse_norm = 1.0 / bearing_norm;  // one division, not three (it runs per sample and iteration)
  for (int c = 0; c < 3; ++c) s.b[c] *= inverse_norm;
  s.wr = wr > 0 ? wr : 0;
  s.wt = wt > 0 ? wt : 0;
  return s.wr > 0 || s.wt > 0;
}

/// What the translation step needs of one direction, summed once per solve:
/// [0] sum w^t, [1, 10) sum w^t b b^T, [10, 13) m = sum w^t X, [13, 40) T (3 x 9) with
/// sum w^t b (b^T R X) = T vec(R) forward and sum w^t b (b^T R^T X) = T vec(R) backward, [40] count.
constexpr int kConstants = 41;

SFVO_HOST_DEVICE inline void add_constants(const Sample& s, bool forward, double* acc) {
  acc[0] += s.wt;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) acc[1 + 3 * i + j] += s.wt * s.b[i] * s.b[j];
    acc[10 + i] += s.wt * s.p[i];
  }
  for (int i = 0; i < 3; ++i) {
    const double wb = s.wt * s.b[i];
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) {
        const double outer = forward ? s.b[j] * s.p[k] : s.p[j] * s.b[k];
        acc[13 + 9 * i + 3 * j + k] += wb * outer;
      }
    }
  }
  acc[40] += 1;
}

SFVO_HOST_DEVICE inline void normalize_or_zero(double* v) {
  const double norm = square_root(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  const bool usable = norm > kTinyNorm;
  const double inverse_norm = usable ? 1.0 / norm : 0.0;
  for (int c = 0; c < 3; ++c) v[c] = usable ? v[c] * inverse_norm : 0.0;
}

/// Adds w^r c a^T to the Wahba matrix H (row-major 3x3) for the current R (row-major), t:
/// forward c = norm((b^T X^) b - t) with X^ = R X + t, a = norm(X); backward c = norm(X - t), a = b.
SFVO_HOST_DEVICE inline void add_rotation_term(const Sample& s, bool forward, const double* R, const double* t,
                                               double* H) {
  if (!(s.wr > 0)) return;
  double c[3], a[3];
  if (forward) {
    double x_hat[3], along = 0;
    for (int i = 0; i < 3; ++i) {
      x_hat[i] = R[3 * i] * s.p[0] + R[3 * i + 1] * s.p[1] + R[3 * i + 2] * s.p[2] + t[i];
      along += s.b[i] * x_hat[i];
    }
    for (int i = 0; i < 3; ++i) {
      c[i] = along * s.b[i] - t[i];
      a[i] = s.p[i];
    }
    normalize_or_zero(a);
  } else {
    for (int i = 0; i < 3; ++i) {
      c[i] = s.p[i] - t[i];
      a[i] = s.b[i];
    }
  }
  normalize_or_zero(c);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) H[3 * i + j] += s.wr * c[i] * a[j];
}

/// The Jacobi rotation (c, s) that zeroes A[p][q] of a symmetric matrix, by the smaller angle
/// (below 45 degrees), from app = A[p][p], aqq = A[q][q], apq = A[p][q] != 0.
SFVO_HOST_DEVICE inline void jacobi_rotation(double app, double aqq, double apq, double& c, double& s) {
  const double theta = (aqq - app) / (2.0 * apq);
  // The smaller root of t^2 + 2 theta t - 1 = 0.
  const double tangent = magnitude(theta) > 1e150
                             ? 0.5 / theta
                             : (theta >= 0 ? 1.0 : -1.0) / (magnitude(theta) + square_root(theta * theta + 1.0));
  c = 1.0 / square_root(tangent * tangent + 1.0);
  s = tangent * c;
}

/// A <- J^T A J and V <- V J for the rotation J of (p, q) (compile-time indices keep A and V in
/// registers on the GPU).
template <int n, int p, int q>
SFVO_HOST_DEVICE inline void apply_jacobi_rotation(double (&A)[n][n], double (&V)[n][n], double c, double s) {
  SFVO_UNROLL for (int k = 0; k < n; ++k) {
    const double akp = A[k][p], akq = A[k][q];
    A[k][p] = c * akp - s * akq;
    A[k][q] = s * akp + c * akq;
  }
  SFVO_UNROLL for (int k = 0; k < n; ++k) {
    const double apk = A[p][k], aqk = A[q][k];
    A[p][k] = c * apk - s * aqk;
    A[q][k] = s * apk + c * aqk;
  }
  SFVO_UNROLL for (int k = 0; k < n; ++k) {
    const double vkp = V[k][p], vkq = V[k][q];
    V[k][p] = c * vkp - s * vkq;
    V[k][q] = s * vkp + c * vkq;
  }
}

template <int n, int p, int q>
SFVO_HOST_DEVICE inline void jacobi_step(double (&A)[n][n], double (&V)[n][n]) {
  if (A[p][q] == 0) return;
  double c, s;
  jacobi_rotation(A[p][p], A[q][q], A[p][q], c, s);
  apply_jacobi_rotation<n, p, q>(A, V, c, s);
}

/// One round of two rotations on disjoint index pairs. Neither changes the entries the other's
/// angle is computed from, so both angles come from the same A: two independent chains of
/// divisions and square roots, not one twice as long (they are most of a GPU thread's step).
template <int p1, int q1, int p2, int q2>
SFVO_HOST_DEVICE inline void jacobi_round(double (&A)[4][4], double (&V)[4][4]) {
  const bool first = A[p1][q1] != 0, second = A[p2][q2] != 0;
  double c1 = 1, s1 = 0, c2 = 1, s2 = 0;
  if (first) jacobi_rotation(A[p1][p1], A[q1][q1], A[p1][q1], c1, s1);
  if (second) jacobi_rotation(A[p2][p2], A[q2][q2], A[p2][q2], c2, s2);
  if (first) apply_jacobi_rotation<4, p1, q1>(A, V, c1, s1);
  if (second) apply_jacobi_rotation<4, p2, q2>(A, V, c2, s2);
}

/// Whether the off-diagonal of symmetric A is negligible against its diagonal at float64
/// precision (also true for A = 0).
template <int n>
SFVO_HOST_DEVICE inline bool is_diagonal(const double (&A)[n][n]) {
  double off = 0, diagonal = 0;
  SFVO_UNROLL for (int p = 0; p < n; ++p) {
    diagonal += A[p][p] * A[p][p];
    SFVO_UNROLL for (int q = p + 1; q < n; ++q) off += A[p][q] * A[p][q];
  }
  return !(off > 1e-32 * diagonal);
}

/// Eigen-decomposition of a symmetric 3 x 3 matrix by cyclic Jacobi rotations: A ends diagonal
/// (the eigenvalues), V's columns are the eigenvectors. Exact for repeated eigenvalues, where
/// power iterations would not separate them.
SFVO_HOST_DEVICE inline void jacobi_eigen(double (&A)[3][3], double (&V)[3][3]) {
  SFVO_UNROLL for (int i = 0; i < 3; ++i)
    SFVO_UNROLL for (int j = 0; j < 3; ++j) V[i][j] = i == j ? 1.0 : 0.0;
  for (int sweep = 0; sweep < 32 && !is_diagonal(A); ++sweep) {
    jacobi_step<3, 0, 1>(A, V);
    jacobi_step<3, 0, 2>(A, V);
    jacobi_step<3, 1, 2>(A, V);
  }
}

/// The same for 4 x 4, by the round-robin order (0,1)(2,3), (0,2)(1,3), (0,3)(1,2), from the
/// basis V holds on entry (A given in it: V^T A_original V); V ends as the eigenvectors.
SFVO_HOST_DEVICE inline void jacobi_eigen(double (&A)[4][4], double (&V)[4][4]) {
  for (int sweep = 0; sweep < 32 && !is_diagonal(A); ++sweep) {
    jacobi_round<0, 1, 2, 3>(A, V);
    jacobi_round<0, 2, 1, 3>(A, V);
    jacobi_round<0, 3, 1, 2>(A, V);
  }
}

/// The rotation maximising tr(R^T H) (Wahba; procrustes_rotation's, see procrustes.h): the unit
/// quaternion of Horn's K(H) with the largest eigenvalue. `basis` (row-major 4 x 4, may be null):
/// the eigenvectors of the previous call, where the Jacobi sweeps start and which they are left
/// in. Between iterations of a solve H changes little, so K in that basis is nearly diagonal
/// already and takes fewer sweeps; null (or K = 0) starts from the identity.
SFVO_HOST_DEVICE inline void wahba_rotation(const double* H, double* R, double* basis = nullptr) {
  const double trace = H[0] + H[4] + H[8];
  const double d[3] = {H[5] - H[7], H[6] - H[2], H[1] - H[3]};
  double K[4][4], V[4][4], A[4][4];
  K[0][0] = trace;
  SFVO_UNROLL for (int i = 0; i < 3; ++i) {
    K[0][1 + i] = -d[i];
    K[1 + i][0] = -d[i];
    SFVO_UNROLL for (int j = 0; j < 3; ++j) K[1 + i][1 + j] = H[3 * i + j] + H[3 * j + i] - (i == j ? trace : 0.0);
  }
  bool K_zero = true;
  SFVO_UNROLL for (int i = 0; i < 4; ++i)
    SFVO_UNROLL for (int j = 0; j < 4; ++j) K_zero = K_zero && K[i][j] == 0;
  const bool warm = basis != nullptr && !K_zero;
  SFVO_UNROLL for (int i = 0; i < 4; ++i)
    SFVO_UNROLL for (int j = 0; j < 4; ++j) V[i][j] = warm ? basis[4 * i + j] : (i == j ? 1.0 : 0.0);
  if (warm) {
    double KV[4][4];  // A = V^T K V
    SFVO_UNROLL for (int i = 0; i < 4; ++i)
      SFVO_UNROLL for (int j = 0; j < 4; ++j)
        KV[i][j] = K[i][0] * V[0][j] + K[i][1] * V[1][j] + K[i][2] * V[2][j] + K[i][3] * V[3][j];
    SFVO_UNROLL for (int i = 0; i < 4; ++i)
      SFVO_UNROLL for (int j = 0; j < 4; ++j)
        A[i][j] = V[0][i] * KV[0][j] + V[1][i] * KV[1][j] + V[2][i] * KV[2][j] + V[3][i] * KV[3][j];
    SFVO_UNROLL for (int i = 0; i < 4; ++i)  // exactly symmetric, as K is
      SFVO_UNROLL for (int j = i + 1; j < 4; ++j) A[j][i] = A[i][j];
  } else {
    SFVO_UNROLL for (int i = 0; i < 4; ++i)
      SFVO_UNROLL for (int j = 0; j < 4; ++j) A[i][j] = K[i][j];
  }
  jacobi_eigen(A, V);
  if (basis != nullptr)
    SFVO_UNROLL for (int i = 0; i < 4; ++i)
      SFVO_UNROLL for (int j = 0; j < 4; ++j) basis[4 * i + j] = V[i][j];
  // The eigenvector of the largest eigenvalue (the first of equals), chosen without indexing V
  // by a runtime value.
  double q[4], largest = A[0][0], length = 0;
  SFVO_UNROLL for (int i = 0; i < 4; ++i) q[i] = V[i][0];
  SFVO_UNROLL for (int j = 1; j < 4; ++j) {
    if (A[j][j] > largest) {
      largest = A[j][j];
      SFVO_UNROLL for (int i = 0; i < 4; ++i) q[i] = V[i][j];
    }
  }
  SFVO_UNROLL for (int i = 0; i < 4; ++i) length += q[i] * q[i];
  length = square_root(length);
  for (int i = 0; i < 4; ++i) q[i] = length > 0 ? q[i] / length : (i == 0 ? 1.0 : 0.0);
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double diagonal = w * w - x * x - y * y - z * z;
  // (w^2 - |v|^2) I + 2 v v^T + 2 w [v]x
  R[0] = diagonal + 2 * x * x;
  R[1] = 2 * x * y - 2 * w * z;
  R[2] = 2 * x * z + 2 * w * y;
  R[3] = 2 * y * x + 2 * w * z;
  R[4] = diagonal + 2 * y * y;
  R[5] = 2 * y * z - 2 * w * x;
  R[6] = 2 * z * x - 2 * w * y;
  R[7] = 2 * z * y + 2 * w * x;
  R[8] = diagonal + 2 * z * z;
}

/// Singular values of H (row-major 3x3), descending: square roots of the eigenvalues of H^T H.
SFVO_HOST_DEVICE inline void singular_values(const double* H, double* s) {
  double G[3][3], V[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) G[i][j] = H[i] * H[j] + H[3 + i] * H[3 + j] + H[6 + i] * H[6 + j];
  jacobi_eigen(G, V);
  for (int i = 0; i < 3; ++i) s[i] = square_root(G[i][i] > 0 ? G[i][i] : 0.0);
  SFVO_UNROLL for (int i = 0; i < 3; ++i)
    SFVO_UNROLL for (int j = i + 1; j < 3; ++j)
      if (s[j] > s[i]) {
        const double swap = s[i];
        s[i] = s[j];
        s[j] = swap;
      }
}

/// The translation step of Alg. 1 for rotation R: t = (A_f + A_b + eps I)^-1 (r_f + r_b) from the
/// directions' constants (null where absent). Returns whether the system was well conditioned;
/// t is zero where it was singular.
SFVO_HOST_DEVICE inline bool solve_translation(const double* forward, const double* backward, const double* R,
                                               const Settings& settings, double* t) {
  double A[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0}, r[3] = {0, 0, 0};
  if (forward != nullptr) {
    for (int i = 0; i < 3; ++i) {
      double Rm = 0, Tv = 0;
      for (int j = 0; j < 3; ++j) {
        A[3 * i + j] += (i == j ? forward[0] : 0.0) - forward[1 + 3 * i + j];
        Rm += R[3 * i + j] * forward[10 + j];
      }
      for (int q = 0; q < 9; ++q) Tv += forward[13 + 9 * i + q] * R[q];
      r[i] += -(Rm - Tv);
    }
  }
  if (backward != nullptr) {
    double S[9], RS[9], Tv[3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) S[3 * i + j] = (i == j ? backward[0] : 0.0) - backward[1 + 3 * i + j];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) RS[3 * i + j] = R[3 * i] * S[j] + R[3 * i + 1] * S[3 + j] + R[3 * i + 2] * S[6 + j];
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j)  // A_b = R S R^T
        A[3 * i + j] += RS[3 * i] * R[3 * j] + RS[3 * i + 1] * R[3 * j + 1] + RS[3 * i + 2] * R[3 * j + 2];
      Tv[i] = 0;
      for (int q = 0; q < 9; ++q) Tv[i] += backward[13 + 9 * i + q] * R[q];
    }
    for (int i = 0; i < 3; ++i)  // r_b = m - R T vec(R)
      r[i] += backward[10 + i] - (R[3 * i] * Tv[0] + R[3 * i + 1] * Tv[1] + R[3 * i + 2] * Tv[2]);
  }
  const double scale = (A[0] + A[4] + A[8]) / 3.0;  // mean eigenvalue (A is PSD)
  const double damping = settings.relative_damping * scale + 1e-30;
  A[0] += damping;
  A[4] += damping;
  A[8] += damping;
  // Adjugate: A symmetric, so inv(A) has the columns c0 = a1 x a2, c1 = a2 x a0, c2 = a0 x a1 over det.
  const double* a0 = A;
  const double* a1 = A + 3;
  const double* a2 = A + 6;
  auto cross = [](const double* u, const double* v, double* out) {
    out[0] = u[1] * v[2] - u[2] * v[1];
    out[1] = u[2] * v[0] - u[0] * v[2];
    out[2] = u[0] * v[1] - u[1] * v[0];
  };
  double c0[3], c1[3], c2[3];
  cross(a1, a2, c0);
  cross(a2, a0, c1);
  cross(a0, a1, c2);
  const double det = a0[0] * c0[0] + a0[1] * c0[1] + a0[2] * c0[2];
  const bool singular = magnitude(det) < 2.2250738585072014e-308 * 1e10;
  for (int i = 0; i < 3; ++i) t[i] = singular ? 0.0 : (c0[i] * r[0] + c1[i] * r[1] + c2[i] * r[2]) / det;
  const double kept_det = singular ? 0.0 : det;
  return scale > 0 && kept_det / (scale * scale * scale) > settings.condition_tolerance;
}

/// One problem's iterate and what decides its validity; start_problem initialises it (no member
/// initialisers: the kernel keeps it in shared memory).
struct ProblemState {
  double R[9];
  double t[3];
  double basis[16];  ///< the Wahba eigenvectors of the last iteration (wahba_rotation's warm start)
  double R_start[9];
  double t_start[3];
  bool healthy;
  bool failed;
};

/// The warm start (identity and zero where absent or non-finite, per matrix as PnpSolver does).
template <typename T>
SFVO_HOST_DEVICE inline void start_problem(const ProblemView<T>& v, int64_t problem, ProblemState& state) {
  bool R_finite = v.R_init != nullptr, t_finite = v.t_init != nullptr;
  for (int i = 0; i < 9 && R_finite; ++i) R_finite = is_finite(static_cast<double>(v.R_init[9 * problem + i]));
  for (int i = 0; i < 3 && t_finite; ++i) t_finite = is_finite(static_cast<double>(v.t_init[3 * problem + i]));
  for (int i = 0; i < 9; ++i)
    state.R_start[i] = R_finite ? static_cast<double>(v.R_init[9 * problem + i]) : (i % 4 == 0 ? 1.0 : 0.0);
  for (int i = 0; i < 3; ++i) state.t_start[i] = t_finite ? static_cast<double>(v.t_init[3 * problem + i]) : 0.0;
  for (int i = 0; i < 9; ++i) state.R[i] = state.R_start[i];
  for (int i = 0; i < 3; ++i) state.t[i] = state.t_start[i];
  for (int i = 0; i < 16; ++i) state.basis[i] = i % 5 == 0 ? 1.0 : 0.0;
  state.healthy = true;
  state.failed = false;
}

/// The rest of one iteration once H is summed: rotation, translation, the finiteness guard.
/// Validity follows the last iteration, as in PnpSolver; the singular values are only needed there.
SFVO_HOST_DEVICE inline void finish_iteration(double* H, const double* forward, const double* backward,
                                              const Settings& settings, bool last, ProblemState& state) {
  bool H_finite = true;
  for (int i = 0; i < 9; ++i) H_finite = H_finite && is_finite(H[i]);
  if (!H_finite)
    for (int i = 0; i < 9; ++i) H[i] = 0;  // flags the rotation as unobservable below
  wahba_rotation(H, state.R, state.basis);
  bool rotation_ok = true;
  if (last) {
    double s[3];
    singular_values(H, s);
    rotation_ok = s[0] > 0 && s[1] > settings.rank_tolerance * s[0];
  }
  const bool translation_ok = solve_translation(forward, backward, state.R, settings, state.t);
  bool step_finite = true;
  for (int i = 0; i < 9; ++i) step_finite = step_finite && is_finite(state.R[i]);
  for (int i = 0; i < 3; ++i) step_finite = step_finite && is_finite(state.t[i]);
  state.failed = state.failed || !step_finite;
  if (state.failed) {
    for (int i = 0; i < 9; ++i) state.R[i] = state.R_start[i];
    for (int i = 0; i < 3; ++i) state.t[i] = state.t_start[i];
  }
  state.healthy = rotation_ok && translation_ok;
}

/// Writes the solution: the iterate where valid, the warm start elsewhere.
template <typename T>
SFVO_HOST_DEVICE inline void write_solution(const ProblemView<T>& v, int64_t problem, double count,
                                            const ProblemState& state) {
  bool finite = true;
  for (int i = 0; i < 9; ++i) finite = finite && is_finite(state.R[i]);
  for (int i = 0; i < 3; ++i) finite = finite && is_finite(state.t[i]);
  const bool valid = state.healthy && !state.failed && finite && count >= v.settings.min_correspondences;
  for (int i = 0; i < 9; ++i) v.R_out[9 * problem + i] = static_cast<T>(valid ? state.R[i] : state.R_start[i]);
  for (int i = 0; i < 3; ++i) v.t_out[3 * problem + i] = static_cast<T>(valid ? state.t[i] : state.t_start[i]);
  v.valid_out[problem] = valid;
}

/// The whole solve of one problem on the host (the CUDA kernel splits the loops over threads).
template <typename T>
inline void solve_problem_on_host(const ProblemView<T>& v, int64_t problem) {
  double constants[2][kConstants] = {};
  const DirectionView<T>* directions[2] = {&v.forward, &v.backward};
  for (int d = 0; d < 2; ++d) {
    Sample s;
    for (int64_t i = 0; i < directions[d]->n; ++i)
      if (load_sample(*directions[d], problem, i, s)) add_constants(s, d == 0, constants[d]);
  }
  ProblemState state;
  start_problem(v, problem, state);
  for (int k = 0; k < v.settings.iterations; ++k) {
    double H[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    for (int d = 0; d < 2; ++d) {
      Sample s;
      for (int64_t i = 0; i < directions[d]->n; ++i)
        if (load_sample(*directions[d], problem, i, s)) add_rotation_term(s, d == 0, state.R, state.t, H);
    }
    finish_iteration(H, v.forward.n > 0 ? constants[0] : nullptr, v.backward.n > 0 ? constants[1] : nullptr,
                     v.settings, k + 1 == v.settings.iterations, state);
  }
  write_solution(v, problem, constants[0][40] + constants[1][40], state);
}

}  // namespace sfvo::fused
