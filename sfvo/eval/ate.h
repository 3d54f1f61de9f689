#pragma once

#include <vector>

#include "sfvo/eval/trajectory.h"

namespace sfvo::eval {

/// Absolute trajectory error, translation part: |p_est,k - p_gt,k| for every matched pose k
/// (evo's APE with the translation_part relation). The estimate is expected already aligned.
/// Units: metres. Both trajectories must have the same length (checked; throws std::invalid_argument).
std::vector<double> absolute_translation_errors(const Trajectory& gt, const Trajectory& est);

}  // namespace sfvo::eval
