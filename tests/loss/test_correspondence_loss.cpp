#include <catch2/catch.hpp>

#include <cmath>

#include "sfvo/loss/correspondence_loss.h"
#include "sfvo/loss/sfvo_loss.h"
#include "tests/support.h"

using namespace sfvo::loss;

namespace {

using sfvo::test::kF64;

CorrespondenceInputs constant_frames(int64_t H, int64_t W, int64_t h, int64_t w) {
  CorrespondenceInputs in;
  in.left_t = torch::full({1, 3, H, W}, 0.2, kF64);
  in.right_t = torch::full({1, 3, H, W}, 0.6, kF64);
  in.left_t1 = torch::full({1, 3, H, W}, 0.6, kF64);
  in.right_t1 = torch::full({1, 3, H, W}, 0.6, kF64);
  in.flow_forward = torch::zeros({1, 2, h, w}, kF64);
  in.flow_backward = torch::zeros({1, 2, h, w}, kF64);
  in.disparity_t = torch::zeros({1, 1, h, w}, kF64);
  in.disparity_t1 = torch::zeros({1, 1, h, w}, kF64);
  return in;
}

}  // namespace

TEST_CASE("the correspondence loss of constant frames is the hand-computed SSIM loss per pair", "[loss][corr]") {
  // 0.2 against 0.6 gives (1 - 0.2401 / 0.4001) / 2 = 0.08 / 0.4001; left_t1 against right_t1 gives 0.
  const double pair = 0.08 / 0.4001;
  for (const auto resolution : {CorrespondenceResolution::kFlow, CorrespondenceResolution::kImage}) {
    CorrespondenceLossOptions options;
    options.resolution = resolution;
    const LossTerms terms = correspondence_loss(constant_frames(32, 48, 4, 6), options);
    CHECK(terms.term("flow_fwd").item<double>() == Approx(pair).epsilon(1e-12));
    CHECK(terms.term("flow_bwd").item<double>() == Approx(pair).epsilon(1e-12));
    CHECK(terms.term("stereo_t").item<double>() == Approx(pair).epsilon(1e-12));
    CHECK(terms.term("stereo_t1").item<double>() == Approx(0.0).margin(1e-12));
    CHECK(terms.total.item<double>() == Approx(3 * pair).epsilon(1e-12));
  }
}

TEST_CASE("the correct flow and disparity make the correspondence loss vanish on textured frames", "[loss][corr]") {
  torch::manual_seed(3);
  const int64_t H = 12, W = 16;
  const torch::Tensor texture = torch::rand({1, 1, H, W + 4}, kF64);
  using torch::indexing::Slice;
  CorrespondenceInputs in;
  in.left_t = texture.index({Slice(), Slice(), Slice(), Slice(2, 2 + W)});
  in.left_t1 = texture.index({Slice(), Slice(), Slice(), Slice(0, W)});  // the scene moved 2 px right
  in.right_t = texture.index({Slice(), Slice(), Slice(), Slice(3, 3 + W)});  // right(x - 1) = left(x): disparity 1
  in.right_t1 = in.left_t1;                                                 // disparity 0
  in.flow_forward = torch::zeros({1, 2, H, W}, kF64);
  in.flow_forward.select(1, 0).fill_(2.0);
  in.flow_backward = -in.flow_forward;
  in.disparity_t = torch::ones({1, 1, H, W}, kF64);
  in.disparity_t1 = torch::zeros({1, 1, H, W}, kF64);
  const LossTerms exact = correspondence_loss(in);
  for (const auto& term : exact.terms) CHECK(term.second.item<double>() == Approx(0.0).margin(1e-12));
  CHECK(exact.total.item<double>() == Approx(0.0).margin(1e-12));
  // Without eroding the mask, the windows next to the out-of-bounds columns see zeros.
  CorrespondenceLossOptions no_erosion;
  no_erosion.erode_mask = false;
  CHECK(correspondence_loss(in, no_erosion).term("flow_fwd").item<double>() > 1e-3);
  in.flow_forward.zero_();
  CHECK(correspondence_loss(in).term("flow_fwd").item<double>() > 0.05);
}

TEST_CASE("at image resolution a half-resolution flow is upsampled and scaled to image pixels", "[loss][corr]") {
  torch::manual_seed(4);
  const int64_t H = 12, W = 16;
  const torch::Tensor texture = torch::rand({1, 3, H, W + 2}, kF64);
  using torch::indexing::Slice;
  CorrespondenceInputs in = constant_frames(H, W, H / 2, W / 2);
  in.left_t = texture.index({Slice(), Slice(), Slice(), Slice(2, 2 + W)});
  in.left_t1 = texture.index({Slice(), Slice(), Slice(), Slice(0, W)});
  in.flow_forward.select(1, 0).fill_(1.0);  // 1 px at half resolution = 2 px in the images
  CorrespondenceLossOptions options;
  options.resolution = CorrespondenceResolution::kImage;
  CHECK(correspondence_loss(in, options).term("flow_fwd").item<double>() == Approx(0.0).margin(1e-12));
  in.flow_forward.select(1, 0).fill_(2.0);  // read as image pixels, this would be the right value
  CHECK(correspondence_loss(in, options).term("flow_fwd").item<double>() > 0.05);
}

TEST_CASE("a flow that sends every pixel outside gives 0 loss and a finite gradient", "[loss][corr]") {
  CorrespondenceInputs in = constant_frames(8, 8, 8, 8);
  in.flow_forward = torch::full({1, 2, 8, 8}, 100.0, kF64).requires_grad_(true);
  const LossTerms terms = correspondence_loss(in);
  CHECK(terms.term("flow_fwd").item<double>() == 0.0);
  terms.total.backward();
  CHECK(torch::isfinite(in.flow_forward.grad()).all().item<bool>());
}

TEST_CASE("correspondence inputs of mismatched shapes are rejected with the shapes named", "[loss][corr]") {
  CorrespondenceInputs in = constant_frames(16, 16, 2, 2);
  in.disparity_t = torch::zeros({1, 1, 2, 3}, kF64);
  CHECK_THROWS_WITH(correspondence_loss(in), Catch::Contains("expected disparity_t [B, 1, h, w]"));
}

TEST_CASE("the SFVO loss is the sum of its correspondence, pose and confidence terms", "[loss][sfvo]") {
  SfvoLossInputs in;
  in.correspondence = constant_frames(16, 16, 2, 2);
  in.R_gt = torch::eye(3, kF64).unsqueeze(0);
  in.R_pred = torch::tensor({std::cos(0.1), -std::sin(0.1), 0.0, std::sin(0.1), std::cos(0.1), 0.0, 0.0, 0.0, 1.0},
                            kF64).view({1, 3, 3});
  in.t_gt = torch::tensor({0.0, 0.0, 1.0}, kF64).view({1, 3});
  in.t_pred = torch::tensor({0.1, 0.0, 0.8}, kF64).view({1, 3});
  ConfidenceDirection d;
  d.w_translation = torch::tensor({0.1, 0.2}, kF64).view({1, 2});
  d.w_rotation = torch::tensor({0.5, 0.5}, kF64).view({1, 2});
  d.mask = torch::ones({1, 2}, kF64);
  d.X_src = torch::tensor({1.0, 0.0, 0.0, 0.0, 1.0, 0.0}, kF64).view({1, 2, 3});
  d.X_tgt = d.X_src + in.t_gt.unsqueeze(1);  // every implicit translation is t_gt
  d.a = d.X_src;
  d.c = d.X_src;
  d.R_gt = in.R_gt;
  d.t_gt = in.t_gt;
  in.confidence_forward = d;
  in.confidence_backward = d;
  const LossTerms terms = sfvo_loss(in);
  CHECK(terms.terms.size() == 14);
  CHECK(terms.term("trans").item<double>() == Approx(0.3).epsilon(1e-12));
  CHECK(terms.term("rot").item<double>() == Approx(0.1).epsilon(1e-12));
  CHECK(terms.term("conf/fwd/ref_t").item<double>() == Approx(0.025).epsilon(1e-12));
  const double corr = 3 * 0.08 / 0.4001;
  const double conf = 2 * (0.025 + 0.0 + 0.0 + std::acos(1 - 1e-7));
  CHECK(terms.total.item<double>() == Approx(corr + 0.3 + 0.1 + conf).epsilon(1e-6));

  SfvoLossOptions weighted;
  weighted.translation_weight = 2.0;
  weighted.rotation_weight = 30.0;
  const LossTerms w = sfvo_loss(in, weighted);
  CHECK(w.term("trans").item<double>() == Approx(0.6).epsilon(1e-12));
  CHECK(w.term("rot").item<double>() == Approx(3.0).epsilon(1e-12));
  CHECK(w.term("conf/fwd/ref_t").item<double>() == Approx(0.025).epsilon(1e-12));
  CHECK(w.total.item<double>() == Approx(corr + 0.6 + 3.0 + conf).epsilon(1e-6));
}
