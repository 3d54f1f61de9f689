// The confidence study behind sfvo_confidence_maps (paper Figs. 6-7): which pixels move, how weights
// are averaged, and the study's bookkeeping over a sequence with moving cars.
#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <cmath>

#include "sfvo/core/error.h"
#include "sfvo/dataset/open_sequence.h"
#include "sfvo/experiment/confidence_study.h"
#include "tests/dataset/synth_fixture.h"
#include "tests/model/sfvo_test_scene.h"

using namespace sfvo;

namespace {

constexpr int64_t kH = 24, kW = 32;
constexpr double kFx = 30, kFy = 28, kCx = 15.5, kCy = 11.5;

// The exact rigid forward flow of a depth map under T_next_cur, computed point by point.
torch::Tensor rigid_flow(const torch::Tensor& depth, const Eigen::Isometry3d& T_next_cur) {
  auto flow = torch::zeros({1, 2, kH, kW}, torch::kFloat64);
  auto f = flow.accessor<double, 4>();
  const auto d = depth.accessor<double, 4>();
  for (int64_t v = 0; v < kH; ++v) {
    for (int64_t u = 0; u < kW; ++u) {
      const double Z = d[0][0][v][u];
      const Eigen::Vector3d X((u - kCx) / kFx * Z, (v - kCy) / kFy * Z, Z);
      const Eigen::Vector3d Xn = T_next_cur * X;
      f[0][0][v][u] = kFx * Xn.x() / Xn.z() + kCx - u;
      f[0][1][v][u] = kFy * Xn.y() / Xn.z() + kCy - v;
    }
  }
  return flow;
}

struct RigidScene {
  torch::Tensor depth, intrinsics, T;
  Eigen::Isometry3d T_next_cur;
};

RigidScene rigid_scene() {
  RigidScene s;
  s.depth = torch::linspace(2.0, 40.0, kH * kW, torch::kFloat64).view({1, 1, kH, kW});
  s.intrinsics = torch::tensor({kFx, kFy, kCx, kCy}, torch::kFloat64).view({1, 4});
  s.T_next_cur = Eigen::Translation3d(0.1, -0.05, -0.6) * Eigen::AngleAxisd(0.03, Eigen::Vector3d(0.2, 1, 0.1).normalized());
  s.T = torch::from_blob(Eigen::Matrix4d(s.T_next_cur.matrix().transpose()).data(), {1, 4, 4}, torch::kFloat64).clone();
  return s;
}

}  // namespace

TEST_CASE("a rigid scene has no moving pixels and a patch that departs by 2 px is exactly what moves",
          "[experiment][confidence]") {
  const auto s = rigid_scene();
  auto flow = rigid_flow(s.depth, s.T_next_cur);
  CHECK(experiment::moving_pixels(s.depth, flow, s.intrinsics, s.T).sum().item<int64_t>() == 0);
  // A 4x5 block moves 2 px to the right of where the camera motion puts it.
  flow.narrow(2, 6, 4).narrow(3, 10, 5).select(1, 0) += 2.0;
  const auto moving = experiment::moving_pixels(s.depth, flow, s.intrinsics, s.T);
  CHECK(moving.sum().item<int64_t>() == 20);
  CHECK(moving.narrow(2, 6, 4).narrow(3, 10, 5).all().item<bool>());
  // Under a 3 px threshold the same block is static.
  CHECK(experiment::moving_pixels(s.depth, flow, s.intrinsics, s.T, 3.0).sum().item<int64_t>() == 0);
}

TEST_CASE("a point that lands behind the next camera is not marked as moving", "[experiment][confidence]") {
  auto s = rigid_scene();
  // The camera moves 3 m forward (T_next_cur z = -3): points nearer than 3 m end up behind it,
  // where the rigid flow means nothing; give them any flow at all.
  s.T_next_cur = Eigen::Translation3d(0, 0, -3.0) * Eigen::Isometry3d::Identity();
  s.T = torch::eye(4, torch::kFloat64).view({1, 4, 4}).clone();
  s.T[0][2][3] = -3.0;
  auto flow = rigid_flow(s.depth, s.T_next_cur);
  const auto behind = (s.depth < 3.0);
  flow = torch::where(behind.expand({1, 2, kH, kW}), torch::full_like(flow, 50.0), flow);
  REQUIRE(behind.sum().item<int64_t>() > 0);
  CHECK(experiment::moving_pixels(s.depth, flow, s.intrinsics, s.T).sum().item<int64_t>() == 0);
}

TEST_CASE("a weight ratio averages each set over all pairs and is NaN for a set never seen", "[experiment][confidence]") {
  experiment::WeightRatio ratio;
  const auto w = torch::tensor({0.2, 0.4, 0.6, 0.8}, torch::kFloat64).view({1, 1, 2, 2});
  const auto a = torch::tensor({true, true, false, false}).view({1, 1, 2, 2});
  ratio.add(w, a, a.logical_not());
  ratio.add(w * 0.5, a.logical_not(), torch::zeros_like(a));
  // a: 0.2, 0.4 and then 0.3, 0.4 -> 1.3 / 4; b: 0.6, 0.8 -> 0.7.
  CHECK(ratio.mean_a() == Approx(1.3 / 4).epsilon(1e-12));
  CHECK(ratio.mean_b() == Approx(0.7).epsilon(1e-12));
  CHECK(ratio.ratio() == Approx(1.3 / 4 / 0.7).epsilon(1e-12));
  experiment::WeightRatio empty;
  empty.add(w, torch::zeros_like(a), a);
  CHECK(std::isnan(empty.mean_a()));
  CHECK(std::isnan(empty.ratio()));
}

TEST_CASE("the study counts the moving cars of a synthetic sequence and draws one pair", "[experiment][confidence]") {
  const auto& tiny = sfvo::test::tiny_kitti(/*dynamic=*/true);
  const std::shared_ptr<const dataset::StereoSequence> sequence = dataset::open_sequence("kitti-color", tiny.root, "00");
  dataset::SampleOptions options;
  const dataset::StereoPairDataset pairs(std::vector{sequence}, options);
  REQUIRE(pairs.size() == 5);
  torch::manual_seed(3);
  model::SfvoNetwork network(sfvo::test::tiny_network_options(), PnpOptions{});
  network->eval();

  cv::Mat drawing;
  const auto study = experiment::study_confidence(network, pairs, 3, sequence->name(), /*drawn=*/4, &drawing);
  CHECK(study.pairs == 3);
  CHECK(study.decoupled);
  // The share of moving pixels, recomputed from the ground truth of the three measured pairs.
  double share = 0;
  for (size_t k = 0; k < 3; ++k) {
    const auto b = dataset::collate({pairs.get(k, 0)});
    share += experiment::moving_pixels(b.depth, b.flow_fw, b.intrinsics, b.T_next_cur)
                 .logical_and(b.depth_valid.to(torch::kBool))
                 .logical_and(b.flow_fw_valid.to(torch::kBool))
                 .to(torch::kFloat64)
                 .mean()
                 .item<double>() /
             3;
  }
  CHECK(share > 0.005);  // the two cars are in view
  CHECK(study.moving_pixel_share == Approx(share).epsilon(1e-12));
  CHECK(study.pairs_with_moving_pixels == 3);
  // Every valid static 1/8 pixel is far or near, so both halves are populated.
  CHECK(study.rotation_far_near.n_a > 0);
  CHECK(study.rotation_far_near.n_a == study.translation_near_far.n_b);
  CHECK(study.rotation_moving_static.n_a > 0);
  const auto json = study.to_json();
  CHECK(json.at("pairs") == 3);
  CHECK(json.contains("translation_near_over_far"));
  // The residuals of every measured pair, finite and with both kinds of cell.
  const auto& residuals = study.translation_residuals;
  CHECK(residuals.pairs == 3);
  CHECK(residuals.moving_static.n_a > 0);
  CHECK(std::isfinite(residuals.moving_static.ratio()));
  CHECK(residuals.effective_share() > 0);
  CHECK(residuals.effective_share() <= 1.0 + 1e-12);
  CHECK(json.at("translation_residual_uniform_m").get<double>() == Approx(residuals.uniform()));
  // The drawn pair (beyond the measured ones): four panels at twice the 160x96 input, stacked.
  CHECK(drawing.type() == CV_8UC3);
  CHECK(drawing.cols == 2 * 160);
  CHECK(drawing.rows == 4 * 2 * 96);

  CHECK_THROWS_AS(experiment::study_confidence(network, pairs, 0, sequence->name()), InputError);
  CHECK_THROWS_WITH(experiment::study_confidence(network, pairs, 2, sequence->name(), /*drawn=*/5, &drawing),
                    Catch::Contains("kitti/00") && Catch::Contains("below 5"));
  dataset::SampleOptions without_ground_truth;
  without_ground_truth.load_dense_ground_truth = false;
  const dataset::StereoPairDataset bare(std::vector{sequence}, without_ground_truth);
  CHECK_THROWS_WITH(experiment::study_confidence(network, bare, 1, sequence->name()),
                    Catch::Contains("expected dense ground truth"));
}

TEST_CASE("a pair without any valid correspondence adds nothing to the study instead of failing",
          "[experiment][confidence]") {
  const auto& tiny = sfvo::test::tiny_kitti(/*dynamic=*/true);
  const std::shared_ptr<const dataset::StereoSequence> sequence = dataset::open_sequence("kitti-color", tiny.root, "00");
  const dataset::StereoPairDataset pairs(std::vector{sequence}, dataset::SampleOptions{});
  torch::manual_seed(3);
  auto options = sfvo::test::tiny_network_options();
  options.min_disparity = 1e9;  // no disparity passes: every correspondence is invalid
  model::SfvoNetwork network(options, PnpOptions{});
  network->eval();
  cv::Mat drawing;
  const auto study = experiment::study_confidence(network, pairs, 2, sequence->name(), /*drawn=*/0, &drawing);
  CHECK(study.pairs == 2);
  CHECK(study.rotation_far_near.n_a + study.rotation_far_near.n_b == 0);
  CHECK(study.pairs_with_moving_pixels == 0);
  CHECK(study.moving_pixel_share > 0.005);  // the ground truth still has its cars
  CHECK(std::isnan(study.rotation_far_near.ratio()));
  // JSON has no NaN: the file holds null.
  CHECK_THAT(study.to_json().dump(), Catch::Contains("\"rotation_far_over_near\":null"));
  CHECK(drawing.rows == 4 * 2 * 96);
}

TEST_CASE("the translation residuals weigh each cell as L_conf^t does and say how concentrated the weights are",
          "[experiment][confidence]") {
  // Four cells: residuals 0.1, 0.5, 2.0 (moving) and one outside the valid set.
  const auto weights = torch::tensor({0.3, 0.1, 0.6, 0.9}, torch::kFloat64).view({1, 1, 2, 2});
  const auto residual = torch::tensor({0.1, 0.5, 2.0, std::nan("")}, torch::kFloat64).view({1, 1, 2, 2});
  const auto valid = torch::tensor({true, true, true, false}).view({1, 1, 2, 2});
  const auto moving = torch::tensor({false, false, true, true}).view({1, 1, 2, 2});
  const auto near = torch::tensor({true, false, true, false}).view({1, 1, 2, 2});
  experiment::TranslationResiduals r;
  r.add(weights, residual, valid, moving, near);
  CHECK(r.pairs == 1);
  CHECK(r.weighted() == Approx((0.3 * 0.1 + 0.1 * 0.5 + 0.6 * 2.0) / 1.0));
  CHECK(r.uniform() == Approx((0.1 + 0.5 + 2.0) / 3));
  CHECK(r.effective_share() == Approx(1.0 / (0.09 + 0.01 + 0.36) / 3));
  CHECK(r.moving_share() == Approx(0.6));
  CHECK(r.moving_static.mean_a() == Approx(2.0));
  CHECK(r.moving_static.mean_b() == Approx(0.3));
  CHECK(r.static_near_far.mean_a() == Approx(0.1));
  CHECK(r.static_near_far.mean_b() == Approx(0.5));
  // A pair with no valid cell adds nothing; one whose weights are all 0 has no weighted residual.
  r.add(weights, residual, torch::zeros_like(valid), moving, near);
  CHECK(r.pairs == 1);
  experiment::TranslationResiduals zero;
  zero.add(torch::zeros_like(weights), residual, valid, moving, near);
  CHECK(std::isnan(zero.weighted()));
  CHECK(std::isnan(zero.moving_share()));
  CHECK(zero.uniform() == Approx((0.1 + 0.5 + 2.0) / 3));
}
