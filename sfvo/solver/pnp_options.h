#pragma once

#include <string>

namespace sfvo {

/// How the solver uses the confidence weights (paper Table IV).
enum class PnpMode {
  kDecoupled,  ///< separate rotation and translation weights; Wahba (SVD) + linear translation (Alg. 1)
  kCoupled,    ///< one weight per correspondence; weighted least-squares PnP by Gauss-Newton on SE(3)
};

/// How the Wahba rotation update is computed (the same rotation either way).
enum class WahbaMethod {
  kAuto,        ///< the SVD: faster than the quaternion on both devices unless the solve is replayed as a CUDA graph
  kSvd,         ///< LAPACK / cuSOLVER SVD; on CUDA each call synchronises the device with the host
  kQuaternion,  ///< Horn's quaternion by repeated squaring: small batched products, no synchronisation
};

/// Which code runs a solve (the same arithmetic, results within float rounding; tests compare them).
enum class PnpImplementation {
  /// The fused CUDA kernel for inference on CUDA (where it applies, as for kFused; 0.05 against
  /// 1.8 ms per iteration on an H200, docs/solver.md); the tensor path on the CPU, so that CPU
  /// inference stays equal to the traced (exported) model, which always records the tensor path.
  kAuto,
  kTensor,  ///< LibTorch tensor ops, differentiable (training, and CPU solves under auto)
  kFused,   ///< fused wherever no gradient is needed, the host loop on the CPU included; tensor otherwise
};

PnpImplementation pnp_implementation_from_string(const std::string& name);  ///< "auto" | "tensor" | "fused"
std::string to_string(PnpImplementation implementation);

WahbaMethod wahba_method_from_string(const std::string& name);  ///< "auto" | "svd" | "quaternion"
std::string to_string(WahbaMethod method);

PnpMode pnp_mode_from_string(const std::string& name);  ///< "decoupled" | "coupled"; throws naming the value
std::string to_string(PnpMode mode);

struct PnpOptions {
  /// Solver iterations K (paper: 20 from identity in training; fewer suffice when warm-started).
  int iterations = 20;
  PnpMode mode = PnpMode::kDecoupled;
  /// A problem needs at least this many correspondences with positive weight (over both directions).
  int min_correspondences = 3;
  /// Damping of the translation normal equations, relative to their mean eigenvalue (the "eps I"
  /// of Alg. 1 made scale-free, so it neither biases large problems nor vanishes for small weights).
  double relative_damping = 1e-9;
  /// Rotation is unobservable (invalid) when s2 / s1 of the Wahba matrix falls below this.
  double rank_tolerance = 1e-7;
  /// Translation is unobservable (invalid) when det(A) / (tr(A)/3)^3 falls below this.
  double condition_tolerance = 1e-6;
  WahbaMethod wahba = WahbaMethod::kAuto;
  /// The fused solve (one CUDA kernel for all K iterations, fused_pnp.h) runs the decoupled mode
  /// without gradient or history; everything else takes the tensor path.
  PnpImplementation implementation = PnpImplementation::kAuto;
  /// Keep (R, t) after every iteration in PnpSolution::history (convergence studies).
  bool record_history = false;

  /// Throws std::invalid_argument naming every field that violates its rule.
  void validate() const;
};

}  // namespace sfvo
