#include <catch2/catch.hpp>

#include <fstream>
#include <string>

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

TEST_CASE("a finite position too large to square is refused instead of giving inf figures", "[eval][bad-input]") {
  // Found by fuzz/fuzz_evaluation.cpp: one ground-truth z of 9.44e200 m (a mistyped exponent) made
  // every ATE figure inf and its std NaN, printed by sfvo_eval with exit code 0.
  std::ifstream in(sfvo::test::shared_path("fixtures/trajectories/KITTI_00_gt.txt"));
  std::string line, text;
  for (int i = 0; i < 30 && std::getline(in, line); ++i) text += (i == 17 ? line.substr(0, line.rfind(' ')) + " 9.44e200" : line) + "\n";
  const std::string dir = sfvo::test::make_temp_dir("eval_overflow");
  std::ofstream(dir + "/gt.txt") << text;
  std::ofstream(dir + "/est.txt") << text.substr(0, text.find("9.44e200")) << "9.44\n"
                                  << text.substr(text.find("9.44e200") + std::string("9.44e200\n").size());
  for (const Alignment alignment : {Alignment::kSe3, Alignment::kSim3, Alignment::kNone}) {
    sfvo::eval::EvaluationOptions options;
    options.alignment = alignment;
    CHECK_THROWS_WITH(sfvo::eval::evaluate_files(dir + "/gt.txt", TrajectoryFormat::kKitti, dir + "/est.txt",
                                                 TrajectoryFormat::kKitti, options),
                      Catch::Contains("gt.txt and ") && Catch::Contains("est.txt: expected finite errors") &&
                          Catch::Contains("9.44e+200 m in the ground truth"));
  }
  // The same files with the coordinate left as it was evaluate.
  std::ofstream(dir + "/gt.txt") << text.substr(0, text.find("9.44e200")) << "9.44\n"
                                 << text.substr(text.find("9.44e200") + std::string("9.44e200\n").size());
  CHECK(sfvo::eval::evaluate_files(dir + "/gt.txt", TrajectoryFormat::kKitti, dir + "/est.txt", TrajectoryFormat::kKitti)
            .ate_m.rmse < 1e-9);
}
