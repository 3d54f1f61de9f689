#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <random>

#include "sfvo/eval/axis_errors.h"
#include "sfvo/eval/evaluation.h"
#include "sfvo/eval/report.h"
#include "sfvo/eval/rotation_angle.h"
#include "sfvo/eval/rpe.h"

using sfvo::eval::Trajectory;

namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Matrix3d from_rotation_vector(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  return angle > 0 ? Eigen::AngleAxisd(angle, v / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
}

// A forward drive (1 m a frame, a slow turn), and an estimate whose every relative motion is the
// true one followed by the error E_k: a constant 0.3 deg pitch, and a yaw of -0.2 or +0.2 deg
// that comes with +0.1 or -0.1 m sideways, the pair a mid-range scene barely tells apart.
std::pair<Trajectory, Trajectory> biased_drive(int poses) {
  Trajectory gt, est;
  Eigen::Isometry3d T_gt = Eigen::Isometry3d::Identity(), T_est = Eigen::Isometry3d::Identity();
  for (int k = 0; k < poses; ++k) {
    gt.T_w_c.push_back(T_gt);
    est.T_w_c.push_back(T_est);
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    motion.linear() = from_rotation_vector(Eigen::Vector3d(0.0, 0.5 * kDeg, 0.0));
    motion.translation() = Eigen::Vector3d(0.0, 0.0, 1.0);
    const double sign = k % 2 == 0 ? 1.0 : -1.0;
    Eigen::Isometry3d error = Eigen::Isometry3d::Identity();
    error.linear() = from_rotation_vector(Eigen::Vector3d(0.3, -0.2 * sign, 0.0) * kDeg);
    error.translation() = Eigen::Vector3d(0.1 * sign, 0.0, 0.0);
    T_gt = T_gt * motion;
    T_est = T_est * motion * error;
  }
  return {gt, est};
}

sfvo::eval::EvaluationOptions none_alignment() {
  sfvo::eval::EvaluationOptions options;
  options.alignment = sfvo::eval::Alignment::kNone;
  return options;
}

}  // namespace

TEST_CASE("the rotation vector has the rotation's axis and angle over [0, pi)", "[eval][rotation]") {
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  for (double angle : {0.0, 1e-9, 1e-4, 0.3, 1.5, 3.0}) {
    const Eigen::Vector3d axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    const Eigen::Vector3d v = sfvo::eval::rotation_vector_rad(Eigen::AngleAxisd(angle, axis).toRotationMatrix());
    CHECK((v - angle * axis).norm() == Approx(0.0).margin(1e-12));
  }
  // At pi the axis has no sign; the angle is still pi.
  const Eigen::Vector3d half_turn = sfvo::eval::rotation_vector_rad(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix());
  CHECK(std::abs(half_turn.y()) == Approx(M_PI).epsilon(1e-12));
  CHECK(half_turn.x() == Approx(0.0).margin(1e-12));
}

TEST_CASE("axis errors find a constant pitch bias and yaw traded against sideways translation", "[eval][axes]") {
  const auto [gt, est] = biased_drive(41);
  const auto axes = sfvo::eval::axis_errors(sfvo::eval::relative_pose_errors(gt, est));
  REQUIRE(axes.count == 40);
  CHECK(axes.rotation_mean_deg.x() == Approx(0.3).epsilon(1e-9));
  CHECK(axes.rotation_mean_deg.y() == Approx(0.0).margin(1e-9));  // 20 frames each way
  CHECK(axes.rotation_rmse_deg.y() == Approx(0.2).epsilon(1e-9));
  CHECK(axes.rotation_rmse_deg.z() == Approx(0.0).margin(1e-9));
  // E_k lives in the ground truth's next frame; the estimate's error is there exactly E_k.
  CHECK(axes.translation_rmse_m.x() == Approx(0.1).epsilon(1e-9));
  CHECK(axes.translation_mean_m.norm() == Approx(0.0).margin(1e-9));
  CHECK(axes.rotation_translation_correlation(1, 0) == Approx(-1.0).epsilon(1e-9));
  // The pitch error never changes and no error lies along y or z: no correlation is defined there.
  CHECK(std::isnan(axes.rotation_translation_correlation(0, 0)));
  CHECK(std::isnan(axes.rotation_translation_correlation(1, 1)));
}

TEST_CASE("the axis rmse make up the RPE rmse, and the report writes undefined correlations as null",
          "[eval][axes]") {
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0.0, 0.02);
  Trajectory gt, est;
  Eigen::Isometry3d T_gt = Eigen::Isometry3d::Identity(), T_est = Eigen::Isometry3d::Identity();
  for (int k = 0; k < 30; ++k) {
    gt.T_w_c.push_back(T_gt);
    est.T_w_c.push_back(T_est);
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    motion.translation() = Eigen::Vector3d(0.1, 0.0, 0.8);
    Eigen::Isometry3d error = Eigen::Isometry3d::Identity();
    error.linear() = from_rotation_vector(Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    error.translation() = Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    T_gt = T_gt * motion;
    T_est = T_est * motion * error;
  }
  const auto result = sfvo::eval::evaluate_trajectories(gt, "gt", est, "est", none_alignment());
  const auto& axes = result.rpe_axes;
  CHECK(axes.translation_rmse_m.squaredNorm() == Approx(std::pow(result.rpe_translation_m.rmse, 2)).epsilon(1e-12));
  CHECK(axes.rotation_rmse_deg.squaredNorm() == Approx(std::pow(result.rpe_rotation_deg.rmse, 2)).epsilon(1e-12));
  CHECK(axes.rotation_translation_correlation.cwiseAbs().maxCoeff() < 0.7);  // independent noise

  const auto [drive_gt, drive_est] = biased_drive(11);
  const auto json = sfvo::eval::to_json(
      sfvo::eval::evaluate_trajectories(drive_gt, "gt", drive_est, "est", none_alignment()));
  const auto& rpe_axes = json.at("rpe_axes");
  CHECK(rpe_axes.at("rotation_deg_mean").at(0).get<double>() == Approx(0.3).epsilon(1e-9));
  CHECK(rpe_axes.at("correlation_rotation_translation").at(1).at(0).get<double>() == Approx(-1.0).epsilon(1e-9));
  CHECK(rpe_axes.at("correlation_rotation_translation").at(0).at(0).is_null());
}
