#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "sfvo/loss/confidence_loss.h"
#include "tests/support.h"

using namespace sfvo::loss;

namespace {

using sfvo::test::kF64;

torch::Tensor rz90() { return torch::tensor({0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0}, kF64).view({1, 3, 3}); }

torch::Tensor points(std::initializer_list<double> values) {
  return torch::tensor(std::vector<double>(values), kF64).view({1, -1, 3});
}

bool finite(const torch::Tensor& t) { return torch::isfinite(t).all().item<bool>(); }

// Two correspondences under a quarter turn about z and a unit step along z, worked out by hand in
// the tests below: translation weights 0.1 and 0.2, rotation weights 0 and 1.
ConfidenceDirection two_point_direction() {
  ConfidenceDirection d;
  d.w_translation = torch::tensor({0.1, 0.2}, kF64).view({1, 2});
  d.w_rotation = torch::tensor({0.0, 1.0}, kF64).view({1, 2});
  d.mask = torch::ones({1, 2}, kF64);
  d.X_src = points({1, 0, 0, 0, 2, 0});
  d.X_tgt = points({0, 1, 1, -2, 0, 3});
  d.a = points({1, 0, 0, 1, 0, 0});
  d.c = points({0, 0, 1, 0, 0, 1});
  d.R_gt = rz90();
  d.t_gt = torch::tensor({0.0, 0.0, 1.0}, kF64).view({1, 3});
  return d;
}

}  // namespace

TEST_CASE("the reference confidence loss of weights 0.1 and 0.2 is mean(0.05, 0) = 0.025", "[loss][confidence]") {
  const torch::Tensor w = torch::tensor({0.1, 0.2}, kF64).view({1, 2});
  CHECK(confidence_reference_loss(w, torch::ones_like(w)).item<double>() == Approx(0.025).epsilon(1e-12));
  const torch::Tensor first_only = torch::tensor({1.0, 0.0}, kF64).view({1, 2});
  CHECK(confidence_reference_loss(w, first_only).item<double>() == Approx(0.05).epsilon(1e-12));
}

TEST_CASE("the translation confidence loss weighs each implicit translation's error", "[loss][confidence]") {
  // R_gt = 90 degrees about z, t_gt = (0, 0, 1). By hand, t_i = X_tgt,i - R_gt X_src,i:
  //   (1,0,0) -> (0,1,0); X_tgt (0,1,1): t_1 = (0,0,1), error 0
  //   (0,2,0) -> (-2,0,0); X_tgt (-2,0,3): t_2 = (0,0,3), error 2
  //   (0,0,1) -> (0,0,1); X_tgt (1,0,2): t_3 = (1,0,1), error 1
  // w = (1, 1, 2) -> wbar = (0.25, 0.25, 0.5): log(1 + 0.5 + 0.5) = log 2.
  const torch::Tensor X_src = points({1, 0, 0, 0, 2, 0, 0, 0, 1});
  const torch::Tensor X_tgt = points({0, 1, 1, -2, 0, 3, 1, 0, 2});
  const torch::Tensor w = torch::tensor({1.0, 1.0, 2.0}, kF64).view({1, 3});
  const torch::Tensor t_gt = torch::tensor({0.0, 0.0, 1.0}, kF64).view({1, 3});
  const double loss = confidence_translation_loss(w, torch::ones_like(w), X_src, X_tgt, rz90(), t_gt).item<double>();
  CHECK(loss == Approx(std::log(2.0)).epsilon(1e-7));
  // Masking the second correspondence leaves wbar = (1/3, 0, 2/3): log(1 + 2/3), where ignoring the
  // mask gives log 2. A NaN behind the mask must not leak into the loss.
  const torch::Tensor mask = torch::tensor({1.0, 0.0, 1.0}, kF64).view({1, 3});
  CHECK(confidence_translation_loss(w, mask, X_src, X_tgt, rz90(), t_gt).item<double>() ==
        Approx(std::log(5.0 / 3.0)).epsilon(1e-7));
  const torch::Tensor X_tgt_nan = X_tgt.clone();
  X_tgt_nan[0][1][2] = std::numeric_limits<double>::quiet_NaN();
  CHECK(confidence_translation_loss(w, mask, X_src, X_tgt_nan, rz90(), t_gt).item<double>() ==
        Approx(std::log(5.0 / 3.0)).epsilon(1e-7));
  const torch::Tensor w2 = torch::tensor({3.0, 1.0, 0.0}, kF64).view({1, 3});
  const torch::Tensor mask2 = torch::tensor({1.0, 1.0, 0.0}, kF64).view({1, 3});
  CHECK(confidence_translation_loss(w2, mask2, X_src, X_tgt, rz90(), t_gt).item<double>() ==
        Approx(std::log(1.5)).epsilon(1e-7));
}

TEST_CASE("the rotation confidence loss weighs the angle by which R_gt misses each Wahba pair", "[loss][confidence]") {
  // R_gt a: (1,0,0) -> (0,1,0) against c = (0,1,0): angle 0 (acos of the clamp 1 - 1e-7);
  //         (1,0,0) -> (0,1,0) against c = (0,0,1): pi / 2;
  //         (0,0,1) -> (0,0,1) against c = (1,0,1)/sqrt 2: pi / 4.
  const double r = std::sqrt(0.5);
  const torch::Tensor a = points({1, 0, 0, 1, 0, 0, 0, 0, 1});
  const torch::Tensor c = points({0, 1, 0, 0, 0, 1, r, 0, r});
  const torch::Tensor w = torch::tensor({2.0, 1.0, 1.0}, kF64).view({1, 3});
  const double expected = 0.5 * std::acos(1 - 1e-7) + 0.25 * M_PI / 2 + 0.25 * M_PI / 4;
  CHECK(confidence_rotation_loss(w, torch::ones_like(w), a, c, rz90()).item<double>() ==
        Approx(expected).epsilon(1e-7));
  CHECK(expected == Approx(0.5892).epsilon(1e-3));
  // Masking the third pair: wbar = (2/3, 1/3, 0).
  const torch::Tensor mask = torch::tensor({1.0, 1.0, 0.0}, kF64).view({1, 3});
  CHECK(confidence_rotation_loss(w, mask, a, c, rz90()).item<double>() ==
        Approx(2.0 / 3.0 * std::acos(1 - 1e-7) + M_PI / 6).epsilon(1e-7));
}

TEST_CASE("confidence losses are finite with finite gradients for empty masks and all-zero weights",
          "[loss][confidence]") {
  torch::manual_seed(1);
  const int64_t B = 2, N = 5;
  const torch::Tensor X_src = torch::randn({B, N, 3}, kF64);
  const torch::Tensor X_tgt = X_src.clone();  // every error exactly 0 at R = I, t = 0: the |.| kink
  const torch::Tensor a = torch::nn::functional::normalize(torch::randn({B, N, 3}, kF64),
                                                           torch::nn::functional::NormalizeFuncOptions().dim(2));
  const torch::Tensor R = torch::eye(3, kF64).expand({B, 3, 3}).contiguous();
  const torch::Tensor t = torch::zeros({B, 3}, kF64);
  for (const bool empty_mask : {true, false}) {
    const torch::Tensor w = (empty_mask ? torch::rand({B, N}, kF64) : torch::zeros({B, N}, kF64)).requires_grad_(true);
    const torch::Tensor mask = empty_mask ? torch::zeros({B, N}, kF64) : torch::ones({B, N}, kF64);
    const torch::Tensor X = X_src.clone().requires_grad_(true);
    const torch::Tensor a_grad = a.clone().requires_grad_(true);
    const torch::Tensor total = confidence_reference_loss(w, mask) +
                                confidence_translation_loss(w, mask, X, X_tgt, R, t) +
                                confidence_rotation_loss(w, mask, a_grad, a, R);  // c = R a: angle 0
    total.backward();
    CHECK(finite(total));
    CHECK(finite(w.grad()));
    CHECK(finite(X.grad()));
    CHECK(finite(a_grad.grad()));
    if (empty_mask) {
      // Nothing is left to weigh: every term is 0 and no weight gets a gradient (a loss that ignored
      // the mask would give the rotation term's clamp floor, 4.5e-4 rad, here).
      CHECK(std::abs(total.item<double>()) < 1e-12);
      CHECK(w.grad().abs().max().item<double>() == 0.0);
    } else {
      // All-zero weights: only the reference term, ReLU(0.15 - 0), is left.
      CHECK(total.item<double>() == Approx(0.15).epsilon(1e-9));
    }
  }
}

TEST_CASE("confidence_loss sums both directions' four terms", "[loss][confidence]") {
  ConfidenceDirection d = two_point_direction();
  const LossTerms terms = confidence_loss(d, d);
  REQUIRE(terms.terms.size() == 8);
  CHECK(terms.term("fwd/ref_t").item<double>() == Approx(0.025));
  CHECK(terms.term("bwd/ref_r").item<double>() == Approx(0.075));         // mean(0.15, 0)
  CHECK(terms.term("fwd/trans").item<double>() == Approx(std::log1p(2.0 * 2.0 / 3.0)).epsilon(1e-7));  // wbar (1/3, 2/3)
  CHECK(terms.term("bwd/rot").item<double>() == Approx(M_PI / 2).epsilon(1e-7));
  double sum = 0.0;
  for (const auto& term : terms.terms) sum += term.second.item<double>();
  CHECK(terms.total.item<double>() == Approx(sum).epsilon(1e-14));
  CHECK_THROWS_AS(terms.term("nope"), c10::Error);
}

TEST_CASE("the log-weight reference loss is margin·mean(log(margin / w)) over the weights under the margin",
          "[loss][confidence]") {
  const double m = 0.15;
  // w = m, m/e, m/e³ and 0.9: shortfalls 0, 1, 3 and none, so 0.15 · (0 + 1 + 3 + 0) / 4.
  const torch::Tensor w = torch::tensor({m, m / std::exp(1.0), m / std::exp(3.0), 0.9}, kF64).view({1, 4});
  CHECK(confidence_log_reference_loss(w.log(), torch::ones_like(w)).item<double>() == Approx(0.15).epsilon(1e-12));
  const torch::Tensor last_two = torch::tensor({0.0, 0.0, 1.0, 1.0}, kF64).view({1, 4});
  CHECK(confidence_log_reference_loss(w.log(), last_two).item<double>() == Approx(0.225).epsilon(1e-12));
  // Just under the margin it is the paper's ReLU(m - w) to first order.
  const torch::Tensor near = torch::full({1, 1}, m - 1e-6, kF64);
  CHECK(confidence_log_reference_loss(near.log(), torch::ones_like(near)).item<double>() ==
        Approx(confidence_reference_loss(near, torch::ones_like(near)).item<double>()).epsilon(1e-5));
  ConfidenceLossOptions off;
  off.reference_margin = 0.0;
  CHECK(confidence_log_reference_loss(w.log(), torch::ones_like(w), off).item<double>() == 0.0);
}

TEST_CASE("through a saturated sigmoid the log-weight reference term keeps its gradient; the paper's loses it",
          "[loss][confidence]") {
  // Logit -30: w = 9.4e-14. The paper's term pulls the logit up by w(1-w) ≈ 1e-13, the log form by
  // margin·(1 - w) ≈ 0.15: a collapsed head is lifted again only by the latter.
  const torch::Tensor logit = torch::full({1, 1}, -30.0, kF64).requires_grad_(true);
  const torch::Tensor mask = torch::ones({1, 1}, kF64);
  confidence_reference_loss(torch::sigmoid(logit), mask).backward();
  const double paper = logit.grad().item<double>();
  logit.mutable_grad().zero_();
  confidence_log_reference_loss(torch::log_sigmoid(logit), mask).backward();
  const double log_form = logit.grad().item<double>();
  CHECK(paper == Approx(-std::exp(-30.0)).epsilon(1e-6));
  CHECK(log_form == Approx(-0.15).epsilon(1e-9));
  // Float32 logit -120: the weight is exactly 0, its log is still finite and still lifts.
  const torch::Tensor deep = torch::full({1, 1}, -120.0f).requires_grad_(true);
  REQUIRE(torch::sigmoid(deep).item<float>() == 0.0f);
  const auto value = confidence_log_reference_loss(torch::log_sigmoid(deep), torch::ones({1, 1}));
  value.backward();
  CHECK(value.item<float>() == Approx(0.15 * (120.0 + std::log(0.15))).epsilon(1e-5));
  CHECK(deep.grad().item<float>() == Approx(-0.15).epsilon(1e-5));
}

TEST_CASE("under the log-weight form confidence_loss adds logref terms and records the paper's beside them",
          "[loss][confidence]") {
  ConfidenceDirection d = two_point_direction();
  ConfidenceLossOptions options;
  options.reference_form = ReferenceForm::kLogWeight;
  try {
    confidence_loss(d, d, options);
    FAIL("expected an error for missing log weights");
  } catch (const c10::Error& e) {
    CHECK_THAT(e.what(), Catch::Contains("log_weight") && Catch::Contains("log_w_translation"));
  }
  d.log_w_translation = d.w_translation.log();
  d.log_w_rotation = torch::tensor({-50.0, 0.0}, kF64).view({1, 2});  // the head's log of a weight of about 0
  const LossTerms terms = confidence_loss(d, d, options);
  REQUIRE(terms.terms.size() == 12);
  CHECK(terms.term("fwd/logref_t").item<double>() == Approx(0.15 * std::log(1.5) / 2).epsilon(1e-12));
  CHECK(terms.term("bwd/logref_r").item<double>() == Approx(0.15 * (50.0 + std::log(0.15)) / 2).epsilon(1e-12));
  CHECK(terms.term("fwd/ref_t").item<double>() == Approx(0.025));  // the paper's, as logged before
  // The total holds the log terms and not the recorded paper ones.
  double sum = 0.0;
  for (const auto& [name, value] : terms.terms) {
    if (name.find("/ref_") == std::string::npos) sum += value.item<double>();
  }
  CHECK(terms.total.item<double>() == Approx(sum).epsilon(1e-14));
}
