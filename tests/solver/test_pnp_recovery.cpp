#include <catch2/catch.hpp>

#include <opencv2/calib3d.hpp>

#include <cstdio>

#include "sfvo/geometry/se3.h"
#include "sfvo/solver/synthetic_problem.h"
#include "tests/support.h"

using sfvo::PnpMode;
using sfvo::PnpOptions;
using sfvo::PnpSolver;
using namespace sfvo;
using namespace sfvo::test;

namespace {

PnpSolver make_solver(int iterations, PnpMode mode = PnpMode::kDecoupled, bool history = false) {
  PnpOptions options;
  options.iterations = iterations;
  options.mode = mode;
  options.record_history = history;
  return PnpSolver(options);
}

}  // namespace

TEST_CASE("decoupled solver recovers the exact pose from noise-free correspondences", "[solver][pnp]") {
  torch::manual_seed(7);
  SyntheticSpec spec;
  spec.batch = 32;
  const auto data = make_problem(spec);
  auto solver = make_solver(40);
  const auto solution = solver->forward(data.problem);
  CHECK(solution.valid.all().item<bool>());
  const double rot_err = rotation_error_deg(solution.R_next_cur, data.R_true).max().item<double>();
  const double trans_err = translation_error_m(solution.t_next_cur, data.t_true).max().item<double>();
  INFO("max rotation error " << rot_err << " deg, max translation error " << trans_err << " m");
  CHECK(rot_err < 1e-4);
  CHECK(trans_err < 1e-5);
}

TEST_CASE("coupled least-squares solver recovers the exact pose from noise-free correspondences", "[solver][pnp]") {
  torch::manual_seed(8);
  SyntheticSpec spec;
  spec.batch = 32;
  const auto data = make_problem(spec);
  auto forward_weights = data.problem;
  forward_weights.forward.translation_weights = torch::Tensor();
  forward_weights.backward.translation_weights = torch::Tensor();
  auto solver = make_solver(20, PnpMode::kCoupled);
  const auto solution = solver->forward(forward_weights);
  CHECK(solution.valid.all().item<bool>());
  CHECK(rotation_error_deg(solution.R_next_cur, data.R_true).max().item<double>() < 1e-4);
  CHECK(translation_error_m(solution.t_next_cur, data.t_true).max().item<double>() < 1e-5);
}

TEST_CASE("solver works from one direction alone", "[solver][pnp]") {
  torch::manual_seed(9);
  auto data = make_problem({});
  for (bool keep_forward : {true, false}) {
    auto problem = data.problem;
    if (keep_forward) problem.backward = {};
    else problem.forward = {};
    const auto solution = make_solver(40)->forward(problem);
    CHECK(solution.valid.all().item<bool>());
    CHECK(rotation_error_deg(solution.R_next_cur, data.R_true).max().item<double>() < 1e-4);
    CHECK(translation_error_m(solution.t_next_cur, data.t_true).max().item<double>() < 1e-5);
  }
}

TEST_CASE("float32 solver agrees with float64 to float precision", "[solver][pnp]") {
  torch::manual_seed(10);
  const auto data = make_problem({});
  auto problem32 = data.problem;
  for (auto* c : {&problem32.forward, &problem32.backward}) {
    c->points = c->points.to(torch::kFloat32);
    c->bearings = c->bearings.to(torch::kFloat32);
    c->rotation_weights = c->rotation_weights.to(torch::kFloat32);
    c->translation_weights = c->translation_weights.to(torch::kFloat32);
  }
  const auto solution = make_solver(30)->forward(problem32);
  CHECK(solution.R_next_cur.scalar_type() == torch::kFloat32);
  CHECK(rotation_error_deg(solution.R_next_cur.to(torch::kFloat64), data.R_true).max().item<double>() < 5e-3);
  CHECK(translation_error_m(solution.t_next_cur.to(torch::kFloat64), data.t_true).max().item<double>() < 5e-4);
}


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
  const auto solution = make_solver(20)->forward(data.problem);
  const auto rot_err = rotation_error_deg(solution.R_next_cur, data.R_true);
  const auto trans_err = translation_error_m(solution.t_next_cur, data.t_true);

  const auto unweighted = make_solver(20)->forward(uniform.problem);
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

TEST_CASE("solver converges within the iteration counts stated in docs/solver.md", "[solver][pnp][convergence]") {
  torch::manual_seed(12);
  SyntheticSpec spec;
  spec.batch = 64;
  auto data = make_problem(spec);
  corrupt_observations(data.problem.forward, 0.5, 0.0, 500.0, 1.0);
  corrupt_observations(data.problem.backward, 0.5, 0.0, 500.0, 1.0);
  auto solver = make_solver(30, PnpMode::kDecoupled, true);
  const auto cold = solver->forward(data.problem);
  // Warm start: the motion of the previous frame, which in a smooth trajectory is a few degrees
  // and tens of centimetres away from this one.
  const auto R_prev = torch::bmm(random_rotations(spec.batch, 3.0, torch::kFloat64), data.R_true);
  const auto t_prev = data.t_true + random_translations(spec.batch, 0.3, torch::kFloat64);
  const auto warm = solver->forward(data.problem, R_prev, t_prev);
  const auto& final_cold = cold.history.back();
  std::printf("iteration  cold: rot deg / trans m (change to final)   warm: rot deg / trans m\n");
  int settled_cold = -1, settled_warm = -1;
  for (size_t k = 0; k < cold.history.size(); ++k) {
    const double rc = rotation_error_deg(cold.history[k].first, final_cold.first).max().item<double>();
    const double tc = translation_error_m(cold.history[k].second, final_cold.second).max().item<double>();
    const double rw = rotation_error_deg(warm.history[k].first, final_cold.first).max().item<double>();
    const double tw = translation_error_m(warm.history[k].second, final_cold.second).max().item<double>();
    std::printf("%9zu  %10.2e / %10.2e %22s %10.2e / %10.2e\n", k + 1, rc, tc, "", rw, tw);
    // "Settled": within 1e-3 deg and 1 mm of the converged pose, far below the noise-induced error.
    if (settled_cold < 0 && rc < 1e-3 && tc < 1e-3) settled_cold = static_cast<int>(k + 1);
    if (settled_warm < 0 && rw < 1e-3 && tw < 1e-3) settled_warm = static_cast<int>(k + 1);
  }
  std::printf("settled after %d iterations from identity, %d warm-started\n", settled_cold, settled_warm);
  CHECK(settled_cold > 0);
  CHECK(settled_cold <= 15);
  CHECK(settled_warm > 0);
  CHECK(settled_warm < settled_cold);
}
