#include <catch2/catch.hpp>

#include <fstream>
#include <set>

#include <opencv2/imgcodecs.hpp>

#include "sfvo/core/error.h"
#include "sfvo/eval/evaluation.h"
#include "sfvo/eval/plot.h"
#include "sfvo/eval/report.h"
#include "tests/support.h"

using sfvo::eval::Trajectory;

namespace {

// A 20 m square loop (too short for the KITTI metric) and a copy shifted by 0.1 m along x.
std::pair<Trajectory, Trajectory> short_loop() {
  Trajectory gt, est;
  for (int i = 0; i < 40; ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    const double s = (i % 10) * 0.5;
    const int side = i / 10;
    T.translation() = side == 0 ? Eigen::Vector3d(s, 0, 0)
                      : side == 1 ? Eigen::Vector3d(5, 0, s)
                      : side == 2 ? Eigen::Vector3d(5 - s, 0, 5)
                                  : Eigen::Vector3d(0, 0, 5 - s);
    gt.T_w_c.push_back(T);
    T.translation().x() += (i % 2 == 0 ? 0.1 : -0.1);
    est.T_w_c.push_back(T);
  }
  return {gt, est};
}

}  // namespace

TEST_CASE("the JSON report has exactly the documented keys and null for undefined metrics", "[eval][report]") {
  const auto [gt, est] = short_loop();
  const auto result = sfvo::eval::evaluate_trajectories(gt, "gt", est, "est");
  const nlohmann::json json = sfvo::eval::to_json(result);
  std::set<std::string> keys;
  for (const auto& item : json.items()) keys.insert(item.key());
  CHECK(keys == std::set<std::string>{"ate_rmse", "ate_mean", "ate_median", "ate_std", "ate_min", "ate_max",
                                      "rpe_trans_rmse", "rpe_trans_mean", "rpe_trans_median", "rpe_trans_max",
                                      "rpe_rot_deg_rmse", "rpe_rot_deg_mean", "rpe_rot_deg_median", "rpe_rot_deg_max", "rpe_axes",
                                      "rpe_trans_scale_median", "rpe_trans_scale_mean", "rpe_trans_scale_pairs",
                                      "kitti_t_err_percent", "kitti_r_err_deg_per_100m", "matched_poses",
                                      "alignment"});
  CHECK(json["kitti_t_err_percent"].is_null());
  CHECK(json["kitti_r_err_deg_per_100m"].is_null());
  CHECK(json["alignment"] == "se3");
  CHECK(json["matched_poses"] == 40);
  // Alternating +-0.1 m offsets have zero mean: the alignment leaves them and every error is 0.1 m.
  CHECK(json["ate_rmse"].get<double>() == Approx(0.1).epsilon(1e-9));
  CHECK(json["ate_std"].get<double>() == Approx(0.0).margin(1e-9));
  // Consecutive poses disagree by 0.2 m in x.
  CHECK(json["rpe_trans_mean"].get<double>() == Approx(0.2).epsilon(1e-9));
  const std::string report = sfvo::eval::format_report(result);
  CHECK(report.find("SE(3) Umeyama") != std::string::npos);
  CHECK(report.find("KITTI odometry: n/a") != std::string::npos);
}

TEST_CASE("the JSON report's RPE median and max tell one bad frame from a uniform error", "[eval][report]") {
  // Five poses 1 m apart along x; the estimate's last one is 0.5 m too far: the consecutive errors
  // are 0, 0, 0, 0.5 m, so median 0, mean 0.125, max 0.5.
  Trajectory gt, est;
  for (int i = 0; i < 5; ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(i, 0, 0);
    gt.T_w_c.push_back(T);
    if (i == 4) T.translation().x() += 0.5;
    est.T_w_c.push_back(T);
  }
  sfvo::eval::EvaluationOptions options;
  options.alignment = sfvo::eval::Alignment::kNone;
  const auto json = sfvo::eval::to_json(sfvo::eval::evaluate_trajectories(gt, "gt", est, "est", options));
  CHECK(json["rpe_trans_median"].get<double>() == Approx(0.0).margin(1e-12));
  CHECK(json["rpe_trans_mean"].get<double>() == Approx(0.125).epsilon(1e-12));
  CHECK(json["rpe_trans_max"].get<double>() == Approx(0.5).epsilon(1e-12));
  CHECK(json["rpe_rot_deg_max"].get<double>() == Approx(0.0).margin(1e-9));
}

TEST_CASE("the evaluation plot is a readable PNG with both trajectories drawn", "[eval][plot]") {
  const auto [gt, est] = short_loop();
  const auto result = sfvo::eval::evaluate_trajectories(gt, "gt", est, "est");
  const std::string path = sfvo::test::make_temp_dir("plot") + "/eval.png";
  sfvo::eval::PlotOptions options;
  options.title = "short loop";
  sfvo::eval::write_evaluation_plot(path, result, options);
  const cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  REQUIRE_FALSE(image.empty());
  CHECK(image.cols == 2 * options.panel_width_px);
  CHECK(image.rows == options.height_px);
  // The estimate's blue and the error's red both appear.
  int blue = 0, red = 0;
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
      blue += p[0] > 150 && p[2] < 80;
      red += p[2] > 150 && p[0] < 80;
    }
  CHECK(blue > 500);
  CHECK(red > 200);
  CHECK_THROWS_AS(sfvo::eval::write_evaluation_plot("/nonexistent/dir/eval.png", result), sfvo::InputError);
}
