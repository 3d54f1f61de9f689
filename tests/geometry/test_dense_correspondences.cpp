#include <catch2/catch.hpp>

#include "sfvo/geometry/dense_correspondences.h"
#include "sfvo/geometry/projection.h"
#include "sfvo/geometry/so3.h"
#include "sfvo/solver/pnp.h"
#include "tests/support.h"

using namespace sfvo;

namespace {

constexpr int64_t kH = 24, kW = 40;
constexpr double kBaseline = 0.5;

struct RenderedPair {
  torch::Tensor disparity_t, disparity_next;  // [1, H, W]
  torch::Tensor flow_fw, flow_bw;             // [1, 2, H, W]
  torch::Tensor intrinsics, baseline;         // [1, 4], [1]
  torch::Tensor R, t;                         // [1, 3, 3], [1, 3]
};

// Disparity and flow rendered from a known motion: random depths per pixel in both frames, the
// flow of each pixel the projection of its point moved into the other frame.
RenderedPair render(double max_depth) {
  const auto f64 = torch::dtype(torch::kFloat64);
  RenderedPair p;
  p.intrinsics = torch::tensor({{30.0, 31.0, 19.5, 11.5}}, f64);
  p.baseline = torch::tensor({kBaseline}, f64);
  p.R = so3_exp(torch::tensor({{0.02, -0.05, 0.01}}, f64));
  p.t = torch::tensor({{0.1, -0.05, 0.6}}, f64);
  auto flow_of = [&](const torch::Tensor& depth, bool forward) {
    const auto X = back_project(depth, p.intrinsics).reshape({1, kH * kW, 3});
    const auto moved = forward ? torch::bmm(X, p.R.transpose(1, 2)) + p.t.unsqueeze(1)
                               : torch::bmm(X - p.t.unsqueeze(1), p.R);
    const auto target = project(moved, p.intrinsics).pixels;  // [1, HW, 2]
    const auto grid = pixel_grid(kH, kW, f64).reshape({1, kH * kW, 2});
    return (target - grid).reshape({1, kH, kW, 2}).permute({0, 3, 1, 2}).contiguous();
  };
  const auto depth_t = 3.0 + torch::rand({1, kH, kW}, f64) * (max_depth - 3.0);
  const auto depth_next = 3.0 + torch::rand({1, kH, kW}, f64) * (max_depth - 3.0);
  p.disparity_t = 30.0 * kBaseline / depth_t;
  p.disparity_next = 30.0 * kBaseline / depth_next;
  p.flow_fw = flow_of(depth_t, true);
  p.flow_bw = flow_of(depth_next, false);
  return p;
}

Correspondences weighted(const DenseDirection& d) {
  const auto w = d.valid.to(torch::kFloat64);
  return {d.points, d.bearings, w, w.clone(), {}};
}

}  // namespace

TEST_CASE("dense correspondences of rendered flow and disparity are solved exactly by the PnP", "[geometry][dense]") {
  torch::manual_seed(3);
  const auto p = render(20.0);
  const auto dense = dense_correspondences(p.disparity_t, p.disparity_next, p.flow_fw, p.flow_bw, p.intrinsics,
                                           p.baseline, 0.1);
  CHECK(dense.forward.points.sizes() == torch::IntArrayRef({1, kH * kW, 3}));
  // Some pixels move out of view; most stay.
  const double kept = dense.forward.valid.to(torch::kFloat64).mean().item<double>();
  CHECK(kept > 0.5);
  CHECK(kept < 1.0);
  PnpOptions options;
  options.mode = PnpMode::kCoupled;
  options.iterations = 10;
  PnpSolver solver(options);
  PnpProblem problem{weighted(dense.forward), weighted(dense.backward)};
  problem.forward.translation_weights = torch::Tensor();
  problem.backward.translation_weights = torch::Tensor();
  const auto solution = solver->forward(problem);
  REQUIRE(solution.valid.item<bool>());
  CHECK(test::max_abs_diff(solution.R_next_cur, p.R) < 1e-9);
  CHECK(test::max_abs_diff(solution.t_next_cur, p.t) < 1e-9);
}

TEST_CASE("dense correspondences drop small disparities and flow that leaves the image", "[geometry][dense]") {
  torch::manual_seed(4);
  auto p = render(20.0);
  p.disparity_t.index_put_({0, 0, 0}, 0.05);                   // too far
  p.flow_fw.index_put_({0, 0, 5, 5}, 1000.0);                  // out of the image
  p.flow_fw.index_put_({0, 1, 6, 6}, std::nan(""));           // no flow
  p.disparity_t.index_put_({0, 7, 7}, std::numeric_limits<double>::infinity());
  const auto d = dense_direction(p.disparity_t, p.flow_fw, p.intrinsics, p.baseline, 0.1);
  CHECK_FALSE(d.valid[0][0].item<bool>());
  CHECK_FALSE(d.valid[0][5 * kW + 5].item<bool>());
  CHECK_FALSE(d.valid[0][6 * kW + 6].item<bool>());
  CHECK_FALSE(d.valid[0][7 * kW + 7].item<bool>());
  CHECK(torch::isfinite(d.points).all().item<bool>());
  CHECK(torch::isfinite(d.bearings).all().item<bool>());
  // The valid point's bearing is the unit ray through its flow's end pixel.
  const int64_t k = 10 * kW + 12;
  REQUIRE(d.valid[0][k].item<bool>());
  const double u = 12 + p.flow_fw[0][0][10][12].item<double>(), v = 10 + p.flow_fw[0][1][10][12].item<double>();
  const auto ray = torch::tensor({(u - 19.5) / 30.0, (v - 11.5) / 31.0, 1.0}, torch::kFloat64);
  CHECK(test::max_abs_diff(d.bearings[0][k], ray / ray.norm()) < 1e-12);
  CHECK(d.points[0][k][2].item<double>() == Approx(30.0 * kBaseline / p.disparity_t[0][10][12].item<double>()));
}

TEST_CASE("dense correspondences have finite gradients with invalid and non-finite inputs", "[geometry][dense]") {
  torch::manual_seed(5);
  auto p = render(20.0);
  p.disparity_t.index_put_({0, 1, 1}, 0.0);
  p.flow_fw.index_put_({0, 0, 2, 2}, std::numeric_limits<double>::infinity());
  const auto disparity = p.disparity_t.clone().requires_grad_(true);
  const auto flow = p.flow_fw.clone().requires_grad_(true);
  const auto d = dense_direction(disparity, flow, p.intrinsics, p.baseline, 0.1);
  (d.points.sum() + d.bearings.sum()).backward();
  CHECK(torch::isfinite(disparity.grad()).all().item<bool>());
  CHECK(torch::isfinite(flow.grad()).all().item<bool>());
  CHECK(disparity.grad().abs().sum().item<double>() > 0);
  CHECK(flow.grad().abs().sum().item<double>() > 0);
}

TEST_CASE("dense correspondences reject flow of another size", "[geometry][dense]") {
  const auto disparity = torch::ones({1, 4, 5});
  const auto flow = torch::zeros({1, 2, 4, 6});
  CHECK_THROWS_WITH(dense_direction(disparity, flow, torch::ones({1, 4}), torch::ones({1}), 0.1),
                    Catch::Contains("expected flow of shape [1, 2, 4, 5]"));
}
