#include "sfvo/eval/ate.h"

#include <stdexcept>
#include <string>

namespace sfvo::eval {

std::vector<double> absolute_translation_errors(const Trajectory& gt, const Trajectory& est) {
  if (gt.size() != est.size()) {
    throw std::invalid_argument("absolute_translation_errors: expected equally long trajectories, got " +
                                std::to_string(gt.size()) + " and " + std::to_string(est.size()));
  }
  std::vector<double> errors(gt.size());
  for (std::size_t k = 0; k < gt.size(); ++k) errors[k] = (est.position(k) - gt.position(k)).norm();
  return errors;
}

}  // namespace sfvo::eval
