#include "sfvo/solver/pnp_options.h"

#include <stdexcept>

#include "sfvo/core/number_text.h"

namespace sfvo {

PnpMode pnp_mode_from_string(const std::string& name) {
  if (name == "decoupled") return PnpMode::kDecoupled;
  if (name == "coupled") return PnpMode::kCoupled;
  throw std::invalid_argument("solver.mode: expected \"decoupled\" or \"coupled\", got \"" + name + "\"");
}

std::string to_string(PnpMode mode) { return mode == PnpMode::kDecoupled ? "decoupled" : "coupled"; }

PnpImplementation pnp_implementation_from_string(const std::string& name) {
  if (name == "auto") return PnpImplementation::kAuto;
  if (name == "tensor") return PnpImplementation::kTensor;
  if (name == "fused") return PnpImplementation::kFused;
  throw std::invalid_argument("solver.implementation: expected \"auto\", \"tensor\" or \"fused\", got \"" + name +
                              "\"");
}

std::string to_string(PnpImplementation implementation) {
  switch (implementation) {
    case PnpImplementation::kTensor: return "tensor";
    case PnpImplementation::kFused: return "fused";
    default: return "auto";
  }
}

WahbaMethod wahba_method_from_string(const std::string& name) {
  if (name == "auto") return WahbaMethod::kAuto;
  if (name == "svd") return WahbaMethod::kSvd;
  if (name == "quaternion") return WahbaMethod::kQuaternion;
  throw std::invalid_argument("solver.wahba: expected \"auto\", \"svd\" or \"quaternion\", got \"" + name + "\"");
}

std::string to_string(WahbaMethod method) {
  switch (method) {
    case WahbaMethod::kSvd: return "svd";
    case WahbaMethod::kQuaternion: return "quaternion";
    default: return "auto";
  }
}

void PnpOptions::validate() const {
  std::string problems;
  auto rule = [&](bool ok, const std::string& text) {
    if (!ok) problems += (problems.empty() ? "" : "; ") + text;
  };
  rule(iterations > 0, "solver.iterations = " + std::to_string(iterations) + " violates > 0");
  rule(min_correspondences >= 3, "solver.min_correspondences = " + std::to_string(min_correspondences) + " violates >= 3");
  rule(relative_damping >= 0 && relative_damping < 1, "solver.relative_damping = " + number_text(relative_damping) + " violates 0 <= x < 1");
  rule(rank_tolerance > 0 && rank_tolerance < 1, "solver.rank_tolerance = " + number_text(rank_tolerance) + " violates 0 < x < 1");
  rule(condition_tolerance > 0 && condition_tolerance < 1, "solver.condition_tolerance = " + number_text(condition_tolerance) +
                                                                  " violates 0 < x < 1");
  if (!problems.empty()) throw std::invalid_argument(problems);
}

}  // namespace sfvo
