#include <catch2/catch.hpp>

#include <opencv2/calib3d.hpp>

#include <cstdio>

#include "sfvo/solver/synthetic_problem.h"
#include "tests/support.h"

using namespace sfvo;
using namespace sfvo::test;

namespace {

PnpSolver outlier_study_solver(int iterations) {
  PnpOptions options;
  options.iterations = iterations;
  return PnpSolver(options);
}

}  // namespace

TEST_CASE("weights that down-weight outliers keep the solver accurate under noise and 30% outliers",
          "[solver][pnp][opencv]") {
  torch::manual_seed(11);
  SyntheticSpec spec;
  spec.batch = 8;
  spec.points = 1000;
  auto data = make_problem(spec);
  const double focal = 500.0, noise_px = 0.5;
  // The same corrupted observations, once with the outliers down-weighted and once not.
  auto uniform = data;
  torch::manual_seed(12);
  corrupt_observations(data.problem.forward, noise_px, 0.3, focal, 0.01);
  corrupt_observations(data.problem.backward, noise_px, 0.3, focal, 0.01);
  torch::manual_seed(12);
  corrupt_observations(uniform.problem.forward, noise_px, 0.3, focal, 1.0);
  corrupt_observations(uniform.problem.backward, noise_px, 0.3, focal, 1.0);
  const auto solution = outlier_study_solver(20)->forward(data.problem);
  const auto rot_err = rotation_error_deg(solution.R_next_cur, data.R_true);
  const auto trans_err = translation_error_m(solution.t_next_cur, data.t_true);

  const auto unweighted = outlier_study_solver(20)->forward(uniform.problem);
  const auto rot_err_unweighted = rotation_error_deg(unweighted.R_next_cur, data.R_true);
  const auto trans_err_unweighted = translation_error_m(unweighted.t_next_cur, data.t_true);

  // OpenCV on the same forward correspondences (pixels at f = 500, c = 0).
  double sqpnp_rot = 0, sqpnp_trans = 0, ransac_rot = 0, ransac_trans = 0;
  const cv::Mat K = (cv::Mat_<double>(3, 3) << focal, 0, 0, 0, focal, 0, 0, 0, 1);
  for (int64_t b = 0; b < spec.batch; ++b) {
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
    const auto X = data.problem.forward.points[b];
    const auto u = data.problem.forward.bearings[b];
    for (int64_t i = 0; i < spec.points; ++i) {
      object.emplace_back(X[i][0].item<double>(), X[i][1].item<double>(), X[i][2].item<double>());
      const double z = u[i][2].item<double>();
      image.emplace_back(focal * u[i][0].item<double>() / z, focal * u[i][1].item<double>() / z);
    }
    auto pose_error = [&](const cv::Mat& rvec, const cv::Mat& tvec, double& rot, double& trans) {
      cv::Mat R_cv;
      cv::Rodrigues(rvec, R_cv);
      const auto R = torch::from_blob(const_cast<double*>(R_cv.ptr<double>()), {1, 3, 3}, torch::kFloat64).clone();
      const auto t = torch::from_blob(const_cast<double*>(tvec.ptr<double>()), {1, 3}, torch::kFloat64).clone();
      rot += rotation_error_deg(R, data.R_true[b].unsqueeze(0)).item<double>() / spec.batch;
      trans += translation_error_m(t, data.t_true[b].unsqueeze(0)).item<double>() / spec.batch;
    };
    cv::Mat rvec, tvec;
    cv::solvePnP(object, image, K, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_SQPNP);
    pose_error(rvec, tvec, sqpnp_rot, sqpnp_trans);
    cv::solvePnPRansac(object, image, K, cv::noArray(), rvec, tvec, false, 200, 2.0f, 0.999, cv::noArray(),
                       cv::SOLVEPNP_SQPNP);
    pose_error(rvec, tvec, ransac_rot, ransac_trans);
  }
  std::printf("noise 0.5 px + 30%% outliers, mean over %lld problems (rotation deg / translation m):\n",
              static_cast<long long>(spec.batch));
  std::printf("  SFVO PnP, weighted (bidirectional): %.4f / %.4f\n", rot_err.mean().item<double>(), trans_err.mean().item<double>());
  std::printf("  SFVO PnP, outliers not down-weighted: %.4f / %.4f\n", rot_err_unweighted.mean().item<double>(),
              trans_err_unweighted.mean().item<double>());
  std::printf("  cv::solvePnP SQPNP (forward):       %.4f / %.4f\n", sqpnp_rot, sqpnp_trans);
  std::printf("  cv::solvePnPRansac (forward):       %.4f / %.4f\n", ransac_rot, ransac_trans);

  // Bounds: 0.5 px noise on a 500 px focal gives about 0.06 deg per observation; thousands of
  // them and down-weighted outliers bring the pose within these.
  CHECK(rot_err.max().item<double>() < 0.05);
  CHECK(trans_err.max().item<double>() < 0.005);
  // The weights are what make it robust: without them the outliers pull the pose away.
  CHECK(trans_err.mean().item<double>() < 0.5 * trans_err_unweighted.mean().item<double>());
  // Non-robust SQPnP on the same data is hurt by the outliers, RANSAC is not.
  CHECK(trans_err.mean().item<double>() < sqpnp_trans);
}

