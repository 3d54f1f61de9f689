#pragma once

#include <nlohmann/json.hpp>

#include <string>

#include "sfvo/eval/evaluation.h"

namespace sfvo::eval {

/// The --json document: exactly the keys ate_rmse, ate_mean, ate_median, ate_std, ate_min, ate_max,
/// rpe_trans_rmse, rpe_trans_mean, rpe_rot_deg_rmse, rpe_rot_deg_mean, kitti_t_err_percent,
/// kitti_r_err_deg_per_100m, matched_poses, alignment. Metrics that are undefined for the input (RPE
/// with one pose, KITTI with a path shorter than 100 m) are null, never NaN.
nlohmann::json to_json(const EvaluationResult& result);

/// A human-readable multi-line report that names the alignment (and the Sim(3) scale).
std::string format_report(const EvaluationResult& result);

/// Writes to_json(result) to path atomically. Throws InputError naming the path on failure.
void write_json_report(const std::string& path, const EvaluationResult& result);

}  // namespace sfvo::eval
