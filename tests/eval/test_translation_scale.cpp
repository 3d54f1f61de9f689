// translation_scale: the estimate's frame-to-frame steps along the true ones, as a share of their
// length, beside the RPE that cannot tell a short step from a wrong one.
#include <catch2/catch.hpp>

#include <cmath>
#include <stdexcept>

#include "sfvo/eval/evaluation.h"
#include "sfvo/eval/report.h"
#include "sfvo/eval/translation_scale.h"

using namespace sfvo::eval;

namespace {

// A camera turning a little each frame while it moves `step_m` along its own z and a little x.
Trajectory turning_path(std::size_t poses, double step_m) {
  Trajectory path;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < poses; ++i) {
    path.T_w_c.push_back(T);
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    step.linear() = Eigen::AngleAxisd(0.02 * static_cast<double>(i % 3), Eigen::Vector3d::UnitY()).toRotationMatrix();
    step.translation() = Eigen::Vector3d(0.1, 0.0, 1.0) * step_m;
    T = T * step;
  }
  return path;
}

// The same rotations, every relative translation multiplied by `factor` and `across` (m) added at
// right angles to it.
Trajectory rescaled(const Trajectory& path, double factor, double across) {
  Trajectory out;
  Eigen::Isometry3d T = path.T_w_c[0];
  out.T_w_c.push_back(T);
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    Eigen::Isometry3d step = path.T_w_c[i].inverse() * path.T_w_c[i + 1];
    const Eigen::Vector3d t = step.translation();
    const Eigen::Vector3d normal = t.cross(Eigen::Vector3d::UnitY()).normalized();
    step.translation() = factor * t + across * normal;
    T = T * step;
    out.T_w_c.push_back(T);
  }
  return out;
}

}  // namespace

TEST_CASE("the translation scale is the share of each true step the estimate moves along it", "[eval][scale]") {
  const Trajectory gt = turning_path(12, 0.8);
  const auto exact = translation_scale(gt, gt);
  CHECK(exact.share.count == 11);
  CHECK(exact.share.median == Approx(1.0).epsilon(1e-12));
  // Steps 0.6 as long, with 0.3 m sideways on top: the share is 0.6, whatever the sideways error.
  const auto short_steps = translation_scale(gt, rescaled(gt, 0.6, 0.3));
  CHECK(short_steps.share.median == Approx(0.6).epsilon(1e-9));
  CHECK(short_steps.share.mean == Approx(0.6).epsilon(1e-9));
  // Standing still is 0, moving backwards negative.
  CHECK(translation_scale(gt, rescaled(gt, 0.0, 0.0)).share.median == Approx(0.0).margin(1e-12));
  CHECK(translation_scale(gt, rescaled(gt, -1.0, 0.0)).share.median == Approx(-1.0).epsilon(1e-9));
  // Every second pair (delta 2) spans two steps: still 0.6 of them.
  CHECK(translation_scale(gt, rescaled(gt, 0.6, 0.0), 2).share.median == Approx(0.6).epsilon(1e-9));
}

TEST_CASE("the translation scale leaves out pairs that do not move and refuses unequal trajectories", "[eval][scale]") {
  const Trajectory still = turning_path(6, 0.0);
  const auto none = translation_scale(still, turning_path(6, 1.0));
  CHECK(none.share.count == 0);
  CHECK(none.still_pairs == 5);
  CHECK_THROWS_AS(translation_scale(still, turning_path(5, 1.0)), std::invalid_argument);
  CHECK_THROWS_AS(translation_scale(still, still, 0), std::invalid_argument);

  // Through the evaluation: the JSON writes the median, and null for a ground truth that stands still.
  const Trajectory gt = turning_path(12, 0.8);
  const auto result = evaluate_trajectories(gt, "gt", rescaled(gt, 0.5, 0.0), "est");
  CHECK(result.rpe_translation_scale.share.median == Approx(0.5).epsilon(1e-9));
  const auto json = to_json(result);
  CHECK(json["rpe_trans_scale_median"].get<double>() == Approx(0.5).epsilon(1e-9));
  CHECK(json["rpe_trans_scale_pairs"].get<std::size_t>() == 11);
  CHECK(format_report(result).find("share of its length: median 0.5000") != std::string::npos);
  const auto standing = to_json(evaluate_trajectories(still, "gt", still, "est", {Alignment::kNone}));
  CHECK(standing["rpe_trans_scale_median"].is_null());
  CHECK(standing["rpe_trans_scale_pairs"].get<std::size_t>() == 0);
}
