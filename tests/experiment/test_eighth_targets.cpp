// Whether the 1/8 targets the end-point-error terms teach carry the motion the pose loss asks for:
// ground truth reduced to the network's grid, through the network's geometry and solver.
#include <catch2/catch.hpp>

#include "sfvo/dataset/open_sequence.h"
#include "sfvo/experiment/reduced_ground_truth.h"
#include "sfvo/geometry/so3.h"
#include "sfvo/loss/flow_supervision.h"
#include "sfvo/solver/pnp.h"
#include "tests/dataset/synth_fixture.h"

#include <cmath>

using namespace sfvo;

namespace {

struct PoseError {
  double rotation_deg, translation_m;
};

// The head's initial weights (its depth prior at alpha = 4, docs/architecture.md): far points
// rotation, near points translation. Uniform weights when `depth_prior` is false.
Correspondences weighted(const DenseDirection& d, bool depth_prior) {
  const auto valid = d.valid.to(torch::kFloat32);
  Correspondences c{d.points, d.bearings, valid, valid.clone(), d.valid};
  if (depth_prior) {
    const auto log_z = d.points.select(2, 2).clamp_min(1e-6).log();
    const auto median = std::get<0>(log_z.masked_select(d.valid).median(0));
    const auto offset = 4.0 * (log_z - median).clamp(-2.0, 2.0);
    c.rotation_weights = torch::sigmoid(offset) * valid;
    c.translation_weights = torch::sigmoid(-offset) * valid;
  }
  return c;
}

PoseError solve(const DenseCorrespondences& dense, const torch::Tensor& T_next_cur, PnpMode mode, bool depth_prior) {
  PnpOptions options;
  options.iterations = 20;
  options.mode = mode;
  PnpProblem problem{weighted(dense.forward, depth_prior), weighted(dense.backward, depth_prior)};
  if (mode == PnpMode::kCoupled) {
    problem.forward.translation_weights = torch::Tensor();
    problem.backward.translation_weights = torch::Tensor();
  }
  const auto solution = PnpSolver(options)->forward(problem);
  REQUIRE(solution.valid.item<bool>());
  const auto T = T_next_cur.to(torch::kFloat64);
  const auto R_true = T.narrow(1, 0, 3).narrow(2, 0, 3), t_true = T.narrow(1, 0, 3).select(2, 3);
  const auto dR = torch::matmul(solution.R_next_cur.to(torch::kFloat64), R_true.transpose(1, 2));
  return {rotation_angle(dR).item<double>() * 180.0 / M_PI,
          (solution.t_next_cur.to(torch::kFloat64) - t_true).norm().item<double>()};
}

}  // namespace

TEST_CASE("ground truth reduced to 1/8 gives the sample's motion through the network's geometry and solver",
          "[experiment][targets]") {
  std::shared_ptr<const dataset::StereoSequence> sequence =
      dataset::open_sequence("kitti-color", test::tiny_kitti().root, "00");
  dataset::StereoPairDataset pairs({sequence}, dataset::SampleOptions{});
  REQUIRE(pairs.size() >= 3);
  for (size_t i = 0; i + 1 < pairs.size(); ++i) {
    CAPTURE(i);
    const auto pair = dataset::collate({pairs.get(i, 0)});
    const auto next = dataset::collate({pairs.get(i + 1, 0)});
    const double motion_m = pair.T_next_cur[0].narrow(0, 0, 3).select(1, 3).norm().item<double>();
    REQUIRE(motion_m > 0.5);  // the KITTI layout drives about 0.65 m per frame

    // Exact at full resolution (factor 1); at 1/8 the block means of the fields leave millimetres.
    const auto full = experiment::reduced_ground_truth_correspondences(pair, next, 1, 0.01);
    const auto coupled_full = solve(full, pair.T_next_cur, PnpMode::kCoupled, false);
    CHECK(coupled_full.translation_m < 1e-4);
    CHECK(coupled_full.rotation_deg < 1e-3);
    const auto eighth = experiment::reduced_ground_truth_correspondences(pair, next, 8, 0.01);
    CHECK(eighth.forward.valid.to(torch::kFloat32).mean().item<double>() > 0.5);
    const auto coupled = solve(eighth, pair.T_next_cur, PnpMode::kCoupled, false);
    CHECK(coupled.translation_m < 0.01);
    CHECK(coupled.rotation_deg < 0.01);
    // Algorithm 1 converges under the head's initial depth prior...
    const auto decoupled = solve(eighth, pair.T_next_cur, PnpMode::kDecoupled, true);
    CHECK(decoupled.translation_m < 0.01);
    CHECK(decoupled.rotation_deg < 0.01);
    // ...and diverges under uniform weights on this street scene (docs/solver.md: loop gain above 1),
    // which is why the head starts from that prior.
    const auto uniform = solve(eighth, pair.T_next_cur, PnpMode::kDecoupled, false);
    CHECK(uniform.translation_m > 10 * motion_m);
  }
}

TEST_CASE("an oracle replaces exactly the fields it names", "[experiment][targets]") {
  std::shared_ptr<const dataset::StereoSequence> sequence =
      dataset::open_sequence("kitti-color", test::tiny_kitti().root, "00");
  dataset::StereoPairDataset pairs({sequence}, dataset::SampleOptions{});
  const auto pair = dataset::collate({pairs.get(1, 0)});
  const auto next = dataset::collate({pairs.get(2, 0)});
  // A "network" with the true disparity and zero flow: the flow oracle repairs it, the disparity
  // oracle keeps the zero flow, whose motion is none.
  const auto truth = loss::reduce_field(pair.disparity, pair.disparity_valid, 8);
  const auto truth_next = loss::reduce_field(next.disparity, next.disparity_valid, 8);
  model::SfvoOutput network;
  network.disparity_t = torch::where(truth.valid, truth.values, torch::zeros_like(truth.values));
  network.disparity_t1 = torch::where(truth_next.valid, truth_next.values, torch::zeros_like(truth_next.values));
  network.flow_forward = torch::zeros({1, 2, truth.values.size(2), truth.values.size(3)});
  network.flow_backward = network.flow_forward.clone();
  network.intrinsics = model::eighth_intrinsics(pair.intrinsics);
  const double motion_m = pair.T_next_cur[0].narrow(0, 0, 3).select(1, 3).norm().item<double>();
  const auto flow_oracle =
      experiment::oracle_correspondences(network, pair, next, experiment::OracleFields::kFlow, 0.01);
  CHECK(solve(flow_oracle, pair.T_next_cur, PnpMode::kCoupled, false).translation_m < 0.01);
  const auto disparity_oracle =
      experiment::oracle_correspondences(network, pair, next, experiment::OracleFields::kDisparity, 0.01);
  CHECK(solve(disparity_oracle, pair.T_next_cur, PnpMode::kCoupled, false).translation_m ==
        Approx(motion_m).epsilon(0.05));
  CHECK_THROWS_WITH(experiment::parse_oracle_fields("depth"), Catch::Contains("both, flow or disparity") &&
                                                                   Catch::Contains("depth"));
}

TEST_CASE("reduced ground truth names the missing field of a batch without dense ground truth", "[experiment][targets]") {
  std::shared_ptr<const dataset::StereoSequence> sequence =
      dataset::open_sequence("kitti-color", test::tiny_kitti().root, "00");
  dataset::SampleOptions samples;
  samples.load_dense_ground_truth = false;
  dataset::StereoPairDataset pairs({sequence}, samples);
  const auto pair = dataset::collate({pairs.get(0, 0)});
  CHECK_THROWS_WITH(experiment::reduced_ground_truth_correspondences(pair, pair, 8, 0.01),
                    Catch::Contains("no disparity") && Catch::Contains("dense ground truth"));
}
