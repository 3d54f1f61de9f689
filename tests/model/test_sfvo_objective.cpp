// The glue between the network's outputs and the losses, against values computed by hand.
#include <catch2/catch.hpp>

#include <cmath>
#include <utility>

#include "sfvo/geometry/dense_correspondences.h"
#include "sfvo/loss/confidence_loss.h"
#include "sfvo/model/sfvo_objective.h"
#include "tests/model/sfvo_test_scene.h"

namespace {

constexpr double kFx = 20.0, kBaseline = 0.5;
constexpr int64_t kH = 12, kW = 16;

torch::Tensor intrinsics() { return torch::tensor({kFx, kFx, (kW - 1) / 2.0, (kH - 1) / 2.0}, torch::kFloat64).view({1, 4}); }

// Flow of the fronto-parallel plane Z = z0 seen after moving `forward` along the optical axis:
// pixels scale about the principal point by z0 / (z0 - forward).
torch::Tensor zoom_flow(double z0, double forward) {
  const double s = z0 / (z0 - forward) - 1.0;
  const auto u = torch::arange(kW, torch::kFloat64).view({1, kW}).expand({kH, kW}) - (kW - 1) / 2.0;
  const auto v = torch::arange(kH, torch::kFloat64).view({kH, 1}).expand({kH, kW}) - (kH - 1) / 2.0;
  return torch::stack({u * s, v * s}, 0).unsqueeze(0);  // [1, 2, H, W]
}

torch::Tensor disparity_of(double z) { return torch::full({1, 1, kH, kW}, kFx * kBaseline / z, torch::kFloat64); }

// Dense targets of one value everywhere at a 16x32 input (2x4 at 1/8), all valid: disparity and
// the two flows (x, y) in input pixels.
sfvo::model::DenseTargets uniform_targets(float disparity, std::pair<float, float> forward, std::pair<float, float> backward,
                                          int64_t height = 16, int64_t width = 32) {
  auto flow = [&](std::pair<float, float> xy) {
    return torch::stack({torch::full({height, width}, xy.first), torch::full({height, width}, xy.second)}, 0).unsqueeze(0);
  };
  const auto all = torch::ones({1, 1, height, width}, torch::kBool);
  sfvo::model::DenseTargets targets;
  targets.disparity = torch::full({1, 1, height, width}, disparity);
  targets.disparity_valid = all;
  targets.flow_forward = flow(forward);
  targets.flow_forward_valid = all;
  targets.flow_backward = flow(backward);
  targets.flow_backward_valid = all;
  return targets;
}

}  // namespace

TEST_CASE("exact correspondences have zero confidence translation and rotation residuals", "[model][objective]") {
  const double z0 = 10.0, forward = 1.0;
  const auto source = sfvo::dense_direction(disparity_of(z0), zoom_flow(z0, forward), intrinsics(),
                                            torch::tensor({kBaseline}, torch::kFloat64), 0.01);
  const auto target = sfvo::dense_direction(disparity_of(z0 - forward), zoom_flow(z0 - forward, -forward), intrinsics(),
                                            torch::tensor({kBaseline}, torch::kFloat64), 0.01);
  const auto R = torch::eye(3, torch::kFloat64).unsqueeze(0);
  const auto t = torch::tensor({0.0, 0.0, -forward}, torch::kFloat64).view({1, 3});
  const auto w = torch::full({1, 1, kH, kW}, 0.7, torch::kFloat64);
  const auto d = sfvo::model::confidence_direction(source, target, zoom_flow(z0, forward), w, w, R, t);
  CHECK(d.mask.sum().item<double>() > 0.5 * kH * kW);
  CHECK(sfvo::loss::confidence_translation_loss(d.w_translation, d.mask, d.X_src, d.X_tgt, R, t).item<double>() ==
        Approx(0.0).margin(1e-9));
  // acos near 1 is clamped (ConfidenceLossOptions::cos_clamp): sqrt(2e-7) rad is the floor.
  CHECK(sfvo::loss::confidence_rotation_loss(d.w_rotation, d.mask, d.a, d.c, R).item<double>() ==
        Approx(0.0).margin(1e-3));
}

TEST_CASE("a one-pixel flow error shows as log(1 + Z' / fx) in the confidence translation loss", "[model][objective]") {
  const double z0 = 10.0, forward = 1.0, z1 = z0 - forward;
  auto flow = zoom_flow(z0, forward);
  flow.select(1, 0).add_(1.0);  // every match one pixel to the right
  const auto source = sfvo::dense_direction(disparity_of(z0), flow, intrinsics(), torch::tensor({kBaseline}, torch::kFloat64), 0.01);
  const auto target = sfvo::dense_direction(disparity_of(z1), zoom_flow(z1, -forward), intrinsics(),
                                            torch::tensor({kBaseline}, torch::kFloat64), 0.01);
  const auto R = torch::eye(3, torch::kFloat64).unsqueeze(0);
  const auto t = torch::tensor({0.0, 0.0, -forward}, torch::kFloat64).view({1, 3});
  const auto w = torch::full({1, 1, kH, kW}, 0.5, torch::kFloat64);
  const auto d = sfvo::model::confidence_direction(source, target, flow, w, w, R, t);
  // The matched target point sits z1 / fx metres to the right of the true one: |t_i - t| = z1 / fx.
  CHECK(sfvo::loss::confidence_translation_loss(d.w_translation, d.mask, d.X_src, d.X_tgt, R, t).item<double>() ==
        Approx(std::log1p(z1 / kFx)).epsilon(1e-9));
  // The Wahba pair misses by the angle of one pixel seen from the point's bearing (about 1 / fx).
  const double angle = sfvo::loss::confidence_rotation_loss(d.w_rotation, d.mask, d.a, d.c, R).item<double>();
  CHECK(angle > 0.5 / kFx);
  CHECK(angle < 1.2 / kFx);
}

TEST_CASE("the photometric term with the true motion equals the flow term of the exact flow", "[model][objective]") {
  auto scene = sfvo::test::plane_scene(64, 128, 8.0, 0.5, 4);
  const auto K8 = sfvo::model::eighth_intrinsics(scene.inputs.intrinsics);
  const double fx8 = K8[0][0].item<double>();
  const double z0 = 8.0, z1 = 7.5;
  // Exact 1/8 fields of the plane: disparity fx b / Z, zoom flow about the principal point.
  const int64_t h = 8, w = 16;
  const double cx8 = K8[0][2].item<double>(), cy8 = K8[0][3].item<double>();
  auto zoom = [&](double s) {
    const auto u = torch::arange(w, torch::kFloat32).view({1, w}).expand({h, w}) - cx8;
    const auto v = torch::arange(h, torch::kFloat32).view({h, 1}).expand({h, w}) - cy8;
    return torch::stack({u * s, v * s}, 0).unsqueeze(0);
  };
  sfvo::model::SfvoOutput out;
  out.disparity_t = torch::full({1, 1, h, w}, static_cast<float>(fx8 * 0.5 / z0));
  out.disparity_t1 = torch::full({1, 1, h, w}, static_cast<float>(fx8 * 0.5 / z1));
  out.flow_forward = zoom(z0 / z1 - 1.0);
  out.flow_backward = zoom(z1 / z0 - 1.0);
  out.intrinsics = K8;
  out.correspondences = sfvo::dense_correspondences(out.disparity_t, out.disparity_t1, out.flow_forward,
                                                    out.flow_backward, K8, scene.inputs.baseline_m, 0.01);
  const auto ones = torch::full({1, 1, h, w}, 0.5f);
  // The four maps; the log maps stay undefined, as for a head that does not return them.
  out.confidence = {};
  out.confidence.rotation_forward = out.confidence.translation_forward = ones;
  out.confidence.rotation_backward = out.confidence.translation_backward = ones;
  out.pose.R_next_cur = torch::eye(3).unsqueeze(0);
  out.pose.t_next_cur = torch::tensor({0.0f, 0.0f, -0.5f}).view({1, 3});
  out.pose.valid = torch::ones({1}, torch::kBool);
  sfvo::model::ObjectiveOptions options;
  options.supervision = sfvo::model::Supervision::kSelf;
  const auto terms = sfvo::model::self_supervised_loss(scene.inputs, out, options);
  CHECK(terms.term("photo/fwd").item<double>() == Approx(terms.term("corr/flow_fwd").item<double>()).margin(1e-5));
  CHECK(terms.term("photo/bwd").item<double>() == Approx(terms.term("corr/flow_bwd").item<double>()).margin(1e-5));
  // A wrong motion warps worse.
  out.pose.t_next_cur = torch::tensor({0.3f, 0.0f, -0.5f}).view({1, 3});
  const auto wrong = sfvo::model::self_supervised_loss(scene.inputs, out, options);
  CHECK(wrong.term("photo/fwd").item<double>() > terms.term("photo/fwd").item<double>() + 0.01);
  // The confidence maps at 0.5 are above the 0.15 margin: no reference penalty.
  CHECK(terms.term("conf/fwd/ref_r").item<double>() == Approx(0.0));
}

TEST_CASE("correspondence supervision adds lambda times the end-point errors at 1/8", "[model][objective]") {
  sfvo::model::SfvoOutput out;
  out.disparity_t = torch::full({1, 1, 2, 4}, 1.5f);
  out.flow_forward = torch::zeros({1, 2, 2, 4});
  out.flow_forward.select(1, 0).fill_(1.0f);
  out.flow_backward = torch::zeros({1, 2, 2, 4});
  // At 1/8: disparity 1.5 px (no error), forward flow (2, 0) (error 1), backward (0, -3) (error 3).
  const auto targets = uniform_targets(12.0f, {16.0f, 0.0f}, {0.0f, -24.0f});
  const auto terms = sfvo::model::correspondence_supervision_loss(out, targets, 0.5);
  CHECK(terms.term("epe/stereo_t").item<double>() == Approx(0.0).margin(1e-5));
  CHECK(terms.term("epe/flow_fwd").item<double>() == Approx(0.5));
  CHECK(terms.term("epe/flow_bwd").item<double>() == Approx(1.5));
  CHECK(terms.total.item<double>() == Approx(2.0));
  // The zero-field references: the targets' mean length, unweighted and outside the total.
  CHECK(terms.term("epe_zero/stereo_t").item<double>() == Approx(1.5));
  CHECK(terms.term("epe_zero/flow_fwd").item<double>() == Approx(2.0));
  CHECK(terms.term("epe_zero/flow_bwd").item<double>() == Approx(3.0));
  CHECK_FALSE(terms.term("epe_zero/flow_fwd").requires_grad());

  sfvo::model::ObjectiveOptions options;
  options.supervision = sfvo::model::Supervision::kSelf;
  options.correspondence_supervision_weight = 1.0;
  auto scene = sfvo::test::plane_scene(64, 128, 8.0, 0.5, 4);
  sfvo::model::SfvoNetwork net(sfvo::test::tiny_network_options(), sfvo::PnpOptions{});
  const auto full = net->forward(scene.inputs);
  CHECK_THROWS_WITH(sfvo::model::objective(scene.inputs, full, scene.T_next_cur, options, nullptr),
                    Catch::Contains("correspondence_supervision_weight"));
}

TEST_CASE("correspondence supervision trains the global-matching outputs too, weighted relative to the propagated ones",
          "[model][objective]") {
  sfvo::model::SfvoOutput out;
  out.disparity_t = torch::full({1, 1, 2, 4}, 1.5f);
  out.flow_forward = torch::zeros({1, 2, 2, 4});
  out.flow_forward.select(1, 0).fill_(2.0f);  // exact
  out.flow_backward = torch::zeros({1, 2, 2, 4});
  out.disparity_t_matching = torch::full({1, 1, 2, 4}, 1.0f);  // 0.5 px short
  out.flow_forward_matching = torch::zeros({1, 2, 2, 4});      // 2 px short
  // No backward matching output: that field is left out.
  const auto targets = uniform_targets(12.0f, {16.0f, 0.0f}, {0.0f, 0.0f});
  const auto terms = sfvo::model::correspondence_supervision_loss(out, targets, 2.0, 0.9);
  CHECK(terms.term("epe/stereo_t_matching").item<double>() == Approx(2.0 * 0.9 * 0.5));
  CHECK(terms.term("epe/flow_fwd_matching").item<double>() == Approx(2.0 * 0.9 * 2.0));
  CHECK_THROWS(terms.term("epe/flow_bwd_matching"));
  CHECK(terms.total.item<double>() == Approx(0.9 + 3.6).margin(1e-5));
  // Weight 0: measured beside the others, outside the total and without a gradient.
  const auto recorded = sfvo::model::correspondence_supervision_loss(out, targets, 2.0, 0.0);
  CHECK(recorded.term("epe/flow_fwd_matching").item<double>() == Approx(2.0));
  CHECK(recorded.total.item<double>() == Approx(0.0).margin(1e-5));

  // Through a network: the propagation takes the matching output detached, so the propagated
  // flow's error alone leaves the matching without a gradient; the matching term gives it one.
  auto scene = sfvo::test::plane_scene(64, 128, 8.0, 0.5, 4);
  sfvo::model::SfvoNetwork net(sfvo::test::tiny_network_options(), sfvo::PnpOptions{});
  auto full = net->forward(scene.inputs);
  REQUIRE(full.flow_forward_matching.defined());
  REQUIRE(full.disparity_t_matching.defined());
  CHECK(full.flow_forward_matching.sizes() == full.flow_forward.sizes());
  CHECK(full.disparity_t1_matching.sizes() == full.disparity_t1.sizes());
  const auto dense = uniform_targets(8.0f, {4.0f, 4.0f}, {-4.0f, -4.0f}, scene.inputs.left_t.size(2),
                                     scene.inputs.left_t.size(3));
  auto matching_grad = [&](double matching_weight) {
    net->zero_grad();
    auto pass = net->forward(scene.inputs);
    pass.flow_forward_matching.retain_grad();
    sfvo::model::correspondence_supervision_loss(pass, dense, 1.0, matching_weight).total.backward();
    return pass.flow_forward_matching.grad();
  };
  CHECK_FALSE(matching_grad(0.0).defined());
  const auto trained = matching_grad(0.9);
  REQUIRE(trained.defined());
  CHECK(trained.abs().sum().item<double>() > 0.0);

  sfvo::model::ObjectiveOptions options;
  CHECK(options.correspondence_matching_weight == 0.9);
  options.correspondence_matching_weight = std::nan("");
  CHECK_THROWS_WITH(options.validate(), Catch::Contains("loss.correspondence_matching_weight = nan violates >= 0 and finite"));
}

TEST_CASE("the flow gain term adds lambda times each flow's gain shortfall at 1/8", "[model][objective]") {
  sfvo::model::SfvoOutput out;
  out.disparity_t = torch::full({1, 1, 2, 4}, 1.5f);
  out.flow_forward = torch::zeros({1, 2, 2, 4});
  out.flow_forward.select(1, 0).fill_(1.0f);   // half of the 2 px at 1/8 below: shortfall 0.5
  out.flow_backward = torch::zeros({1, 2, 2, 4});
  out.flow_backward.select(1, 1).fill_(-3.0f);  // exact
  out.flow_backward.select(1, 0).fill_(2.0f);   // across the motion: the gain does not see it
  const auto targets = uniform_targets(12.0f, {16.0f, 0.0f}, {0.0f, -24.0f});
  const auto terms = sfvo::model::flow_gain_loss(out, targets, 4.0);
  CHECK(terms.term("gain_shortfall/flow_fwd").item<double>() == Approx(2.0).epsilon(1e-6));
  CHECK(terms.term("gain_shortfall/flow_bwd").item<double>() == Approx(0.0).margin(1e-6));
  CHECK(terms.total.item<double>() == Approx(2.0).epsilon(1e-6));

  // Through the objective: only with its weight set, and refused without dense targets.
  sfvo::model::ObjectiveOptions options;
  options.supervision = sfvo::model::Supervision::kSelf;
  auto scene = sfvo::test::plane_scene(64, 128, 8.0, 0.5, 4);
  sfvo::model::SfvoNetwork net(sfvo::test::tiny_network_options(), sfvo::PnpOptions{});
  const auto full = net->forward(scene.inputs);
  CHECK_NOTHROW(sfvo::model::objective(scene.inputs, full, scene.T_next_cur, options, nullptr));
  options.flow_gain_weight = 1.0;
  CHECK_THROWS_WITH(sfvo::model::objective(scene.inputs, full, scene.T_next_cur, options, nullptr),
                    Catch::Contains("flow_gain_weight"));
  options.flow_gain_weight = -1.0;
  CHECK_THROWS_WITH(options.validate(), Catch::Contains("loss.flow_gain_weight = -1 violates >= 0 and finite"));
}

TEST_CASE("the self-supervised loss takes the log-weight reference form from the network's log maps",
          "[model][objective]") {
  torch::manual_seed(3);
  auto scene = sfvo::test::plane_scene(64, 128, 8.0, 0.5, 4);
  sfvo::model::SfvoNetwork net(sfvo::test::tiny_network_options(), sfvo::PnpOptions{});
  auto out = net->forward(scene.inputs);
  sfvo::model::ObjectiveOptions options;
  options.supervision = sfvo::model::Supervision::kSelf;
  const auto paper = sfvo::model::self_supervised_loss(scene.inputs, out, options);
  options.terms.confidence.reference_form = sfvo::loss::ReferenceForm::kLogWeight;
  const auto log_form = sfvo::model::self_supervised_loss(scene.inputs, out, options);
  double expected = paper.total.item<double>();
  for (const char* name : {"fwd/ref_r", "bwd/ref_r", "fwd/ref_t", "bwd/ref_t"}) {
    const std::string ref = std::string("conf/") + name;
    std::string logref = ref;
    logref.insert(logref.rfind('/') + 1, "log");
    CAPTURE(ref);
    CHECK(log_form.term(ref).item<double>() == Approx(paper.term(ref).item<double>()).epsilon(1e-6));
    expected += log_form.term(logref).item<double>() - paper.term(ref).item<double>();
  }
  CHECK(log_form.total.item<double>() == Approx(expected).epsilon(1e-6));
  out.confidence.log_rotation_forward = torch::Tensor();
  CHECK_THROWS_WITH(sfvo::model::self_supervised_loss(scene.inputs, out, options),
                    Catch::Contains("log_weight") && Catch::Contains("fwd"));
}
