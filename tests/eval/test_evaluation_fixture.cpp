#include <catch2/catch.hpp>

#include "sfvo/eval/evaluation.h"
#include "tests/support.h"

using sfvo::eval::Alignment;
using sfvo::eval::TrajectoryFormat;

namespace {

// Reference values of ../shared/fixtures/trajectories/README.md (evo 1.36.5 and the KITTI devkit).
constexpr double kRelative = 1e-6;

sfvo::eval::EvaluationResult evaluate_kitti_00(Alignment alignment) {
  sfvo::eval::EvaluationOptions options;
  options.alignment = alignment;
  return sfvo::eval::evaluate_files(sfvo::test::shared_path("fixtures/trajectories/KITTI_00_gt.txt"),
                                    TrajectoryFormat::kKitti,
                                    sfvo::test::shared_path("fixtures/trajectories/KITTI_00_ORB.txt"),
                                    TrajectoryFormat::kKitti, options);
}

}  // namespace

TEST_CASE("SE(3)-aligned ATE of ORB-SLAM on KITTI 00 matches evo", "[eval][fixture]") {
  const auto result = evaluate_kitti_00(Alignment::kSe3);
  CHECK(result.matched_poses == 4541);
  CHECK(result.ate_m.rmse == Approx(1.30344971).epsilon(kRelative));
  CHECK(result.ate_m.mean == Approx(1.15699713).epsilon(kRelative));
  CHECK(result.ate_m.median == Approx(1.06562477).epsilon(kRelative));
  CHECK(result.ate_m.std == Approx(0.600282269).epsilon(kRelative));
  CHECK(result.ate_m.min == Approx(0.0693132202).epsilon(kRelative));
  CHECK(result.ate_m.max == Approx(3.58794912).epsilon(kRelative));
  CHECK(result.alignment_transform.scale == 1.0);
}

TEST_CASE("Sim(3)-aligned ATE of ORB-SLAM on KITTI 00 matches evo, scale included", "[eval][fixture]") {
  const auto result = evaluate_kitti_00(Alignment::kSim3);
  CHECK(result.ate_m.rmse == Approx(0.937709074).epsilon(kRelative));
  CHECK(result.alignment_transform.scale == Approx(1.00469808).epsilon(kRelative));
}

TEST_CASE("RPE of ORB-SLAM on KITTI 00 over consecutive frames matches evo", "[eval][fixture]") {
  const auto result = evaluate_kitti_00(Alignment::kSe3);
  CHECK(result.rpe_translation_m.count == 4540);
  CHECK(result.rpe_translation_m.rmse == Approx(0.028120377).epsilon(kRelative));
  CHECK(result.rpe_translation_m.mean == Approx(0.019301311).epsilon(kRelative));
  CHECK(result.rpe_rotation_deg.rmse == Approx(0.114973521).epsilon(kRelative));
  CHECK(result.rpe_rotation_deg.mean == Approx(0.059583454).epsilon(kRelative));
}

TEST_CASE("KITTI odometry errors of ORB-SLAM on KITTI 00 match the devkit", "[eval][fixture]") {
  const auto result = evaluate_kitti_00(Alignment::kSe3);
  REQUIRE(result.kitti.has_value());
  CHECK(result.kitti->t_err_percent == Approx(0.699728664).epsilon(kRelative));
  CHECK(result.kitti->r_err_deg_per_100m == Approx(0.253330235).epsilon(kRelative));
}

TEST_CASE("the KITTI metric is independent of the SE(3) alignment", "[eval][fixture]") {
  const auto aligned = evaluate_kitti_00(Alignment::kSe3);
  const auto raw = evaluate_kitti_00(Alignment::kNone);
  REQUIRE(raw.kitti.has_value());
  CHECK(raw.kitti->t_err_percent == Approx(aligned.kitti->t_err_percent).epsilon(1e-9));
  CHECK(raw.kitti->r_err_deg_per_100m == Approx(aligned.kitti->r_err_deg_per_100m).epsilon(1e-9));
  CHECK(raw.ate_m.rmse > aligned.ate_m.rmse);
}
