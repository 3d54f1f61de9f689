// The correspondence study behind sfvo_correspondence_error: a network's disparity and flow
// against a synthetic sequence's dense ground truth, beside a zero field's error.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "sfvo/core/error.h"
#include "sfvo/experiment/checkpoint_on_sequence.h"
#include "sfvo/experiment/correspondence_error_study.h"
#include "sfvo/loss/flow_supervision.h"
#include "tests/dataset/synth_fixture.h"
#include "tests/model/sfvo_test_scene.h"

using namespace sfvo;

namespace {

// The mean length of a pair's ground-truth field at 1/8 over its valid cells, computed here from
// the sample: what the study's zero-field error must be.
double mean_reduced_length(const torch::Tensor& field, const torch::Tensor& valid) {
  const auto reduced = loss::reduce_field(field.unsqueeze(0), valid.unsqueeze(0), 8);
  const auto length = reduced.values.norm(2, 1, /*keepdim=*/true);
  return length.masked_select(reduced.valid).mean().item<double>();
}

// The share of those cells longer than kOutlierCells: a zero field's outlier share.
double long_cell_share(const torch::Tensor& field, const torch::Tensor& valid) {
  const auto reduced = loss::reduce_field(field.unsqueeze(0), valid.unsqueeze(0), 8);
  const auto length = reduced.values.norm(2, 1, /*keepdim=*/true);
  return length.masked_select(reduced.valid).gt(experiment::kOutlierCells).to(torch::kFloat64).mean().item<double>();
}

}  // namespace

TEST_CASE("the correspondence study measures the shipped model's disparity against a zero field's error",
          "[experiment][correspondence]") {
  const auto opened = experiment::open_checkpoint_on_sequence(SFVO_SHIPPED_MODEL, "kitti-color",
                                                              sfvo::test::tiny_kitti().root, "00",
                                                              /*dense_ground_truth=*/true);
  const auto study = experiment::study_correspondence_error(opened.network, *opened.pairs, 0, "kitti/00");
  CHECK(study.pairs == 5);
  CHECK(study.width == opened.width);
  CHECK(study.height == opened.height);
  REQUIRE(study.fields.size() == 6);
  CHECK(study.fields[0].field == "stereo_t");
  CHECK(study.fields[1].field == "flow_fwd");
  CHECK(study.fields[2].field == "flow_bwd");
  CHECK(study.fields[3].field == "stereo_t_matching");
  CHECK(study.fields[4].field == "flow_fwd_matching");
  CHECK(study.fields[5].field == "flow_bwd_matching");
  for (int f = 3; f < 6; ++f) {
    CAPTURE(study.fields[f].field);
    CHECK(study.fields[f].zero_mean == study.fields[f - 3].zero_mean);  // against the same ground truth
  }
  for (const auto& f : study.fields) {
    CAPTURE(f.field, f.mean, f.median, f.zero_mean, f.zero_median, f.beats_zero_share, f.weighted_mean,
            f.weighted_zero_mean);
    CHECK(std::isfinite(f.mean));
    CHECK(f.beats_zero_share >= 0.0);
    CHECK(f.beats_zero_share <= 1.0);
    // The shipped model's backward translation weights are all about 0 (they collapsed in its
    // training, docs/results.md, session 38, and stayed there in session 39's runs): a weighted
    // mean of the backward fields does not exist, and none is made up.
    const bool backward = f.field.rfind("flow_bwd", 0) == 0;
    CHECK(std::isfinite(f.weighted_mean) != backward);
    CHECK((f.weighted_zero_mean > 0.0) != backward);
  }
  // Measured (the model shipped since session 39, trained at 640x192, to which this 160x96
  // sequence is upsampled): 0.84 px at 1/8 against 2.53 for zero disparity, on every pair; both
  // flows beat zero (0.31 against 1.34 forward, 0.28 against 1.50 backward). Session 38's model,
  // at 320x96: 0.45 against 1.26, and 0.33 against 0.67 forward; the one before it: 0.72 against 0.67.
  CHECK(study.fields[0].mean < 0.6 * study.fields[0].zero_mean);
  CHECK(study.fields[0].beats_zero_share == 1.0);
  CHECK(study.fields[1].mean < 0.6 * study.fields[1].zero_mean);
  CHECK(study.fields[2].mean < 0.5 * study.fields[2].zero_mean);
  // Weighted by the head's translation weights, which favour near points (large disparity, large
  // flow): 5.14 px of disparity against 2.53 unweighted.
  CHECK(study.fields[0].weighted_zero_mean > 1.3 * study.fields[0].zero_mean);
  CHECK(study.fields[1].weighted_zero_mean > study.fields[1].zero_mean);
  CHECK(study.fields[1].weighted_mean < study.fields[1].weighted_zero_mean);

  // The zero-field error of one pair is its ground truth's mean length at 1/8.
  const auto one = experiment::study_correspondence_error(opened.network, *opened.pairs, 1, "kitti/00");
  const auto sample = opened.pairs->get(0, 0);
  CHECK(one.fields[0].zero_mean == Approx(mean_reduced_length(sample.disparity, sample.disparity_valid)).epsilon(1e-4));
  CHECK(one.fields[1].zero_mean == Approx(mean_reduced_length(sample.flow_fw, sample.flow_fw_valid)).epsilon(1e-4));
  CHECK(one.fields[2].zero_mean == Approx(mean_reduced_length(sample.flow_bw, sample.flow_bw_valid)).epsilon(1e-4));
  CHECK(one.fields[1].zero_mean > 0.3);  // the motion is there to measure
  // Its zero field's outliers are the cells whose ground truth is over 1 px at 1/8: most of the
  // disparity (1.26 px on average), some of the flow.
  CHECK(one.fields[0].zero_outlier_share ==
        Approx(long_cell_share(sample.disparity, sample.disparity_valid)).epsilon(1e-6));
  CHECK(one.fields[1].zero_outlier_share == Approx(long_cell_share(sample.flow_fw, sample.flow_fw_valid)).epsilon(1e-6));
  CHECK(one.fields[0].zero_outlier_share > 0.3);
  CHECK(one.fields[0].outlier_share < one.fields[0].zero_outlier_share);
  REQUIRE(one.fields[1].pair_errors.size() == 1);
  CHECK(one.fields[1].pair_errors[0] == one.fields[1].mean);
  CHECK(one.fields[1].pair_zero_errors[0] == one.fields[1].zero_mean);
  // Gains, measured: the disparity carries 0.74 of the true one (0.57 under the translation
  // weights), the flows 0.85 forward and 0.89 backward (session 38's model at 320x96: 0.66, 0.61,
  // 0.56 and 0.74). A field taken for another, or a gain of the error, would miss these.
  CHECK(study.fields[0].gain == Approx(0.74).margin(0.05));
  CHECK(study.fields[0].weighted_gain == Approx(0.57).margin(0.05));
  CHECK(study.fields[1].gain == Approx(0.85).margin(0.05));
  CHECK(study.fields[2].gain == Approx(0.89).margin(0.05));
  CHECK(std::isfinite(study.fields[1].weighted_gain));
  CHECK(std::isnan(study.fields[2].weighted_gain));  // no backward translation weight, above
  // The global matching before the propagation: trained since session 38 (the model before it
  // scored 2.5 px there on kitti_static, four times a zero field), it beats zero here too, and the
  // propagation improves on it in each field.
  for (int f = 0; f < 3; ++f) {
    CAPTURE(study.fields[f].field, study.fields[f].mean, study.fields[f + 3].mean);
    CHECK(study.fields[f + 3].mean > study.fields[f].mean);
    CHECK(study.fields[f + 3].mean < 0.6 * study.fields[f + 3].zero_mean);
  }
  CHECK(study.fields[4].gain == Approx(0.84).margin(0.05));  // session 38's model: 0.61
  REQUIRE(study.fields[2].pair_errors.size() == study.pairs);
  CHECK(study.fields[2].pair_errors[0] == Approx(one.fields[2].mean).epsilon(1e-6));

  // A random network on the same pairs: its disparity is far off the shipped model's.
  torch::manual_seed(0);
  model::SfvoNetwork untrained(sfvo::test::tiny_network_options(), PnpOptions{});
  untrained->eval();
  const auto floor = experiment::study_correspondence_error(untrained, *opened.pairs, 0, "kitti/00");
  CAPTURE(floor.fields[0].mean);
  CHECK(floor.fields[0].mean > 1.5 * study.fields[0].mean);
  CHECK(floor.fields[0].gain > 1.5);  // measured 2.47: random disparity, far too long

  // A head whose weights are all 0 (its output layers' biases far below the sigmoid's range):
  // no weighted error exists, and none is made up.
  {
    torch::NoGradGuard no_grad;
    for (auto& p : untrained->named_parameters()) {
      const bool out_layer = p.key().find("confidence.forward_out") == 0 || p.key().find("confidence.backward_out") == 0;
      if (out_layer) p.value().fill_(p.key().size() > 5 && p.key().substr(p.key().size() - 5) == ".bias" ? -1e4 : 0.0);
    }
  }
  const auto weightless = experiment::study_correspondence_error(untrained, *opened.pairs, 1, "kitti/00");
  for (const auto& f : weightless.fields) {
    CAPTURE(f.field);
    CHECK(std::isfinite(f.mean));
    CHECK(std::isnan(f.weighted_mean));
    CHECK(std::isnan(f.weighted_zero_mean));
    CHECK(std::isnan(f.weighted_gain));
    CHECK(std::isfinite(f.gain));
  }
}

TEST_CASE("the field gain is the share of the true field a prediction carries along it", "[experiment][correspondence]") {
  torch::manual_seed(3);
  const auto target = torch::randn({1, 2, 6, 8}, torch::kFloat64);
  const auto valid = torch::ones({1, 1, 6, 8}, torch::kBool);
  const auto uniform = torch::ones({1, 1, 6, 8}, torch::kFloat32);
  // Half the field plus an error at right angles to it in every cell (x, y) -> (-y, x): 0.5 exactly,
  // though the end-point error alone would not tell a shrunk field from a noisy one.
  const auto across = torch::stack({-target.select(1, 1), target.select(1, 0)}, 1);
  CHECK(experiment::field_gain(0.5 * target + 0.3 * across, target, valid, uniform) == Approx(0.5).epsilon(1e-12));
  CHECK(experiment::field_gain(target, target, valid, uniform) == Approx(1.0).epsilon(1e-12));
  CHECK(experiment::field_gain(torch::zeros_like(target), target, valid, uniform) == 0.0);
  // Weights pick cells: a prediction right on the left half and zero on the right half has gain 1
  // where only the left half has weight.
  auto half = target.clone();
  half.narrow(3, 4, 4).zero_();
  auto left = torch::zeros({1, 1, 6, 8}, torch::kFloat32);
  left.narrow(3, 0, 4).fill_(1.0);
  CHECK(experiment::field_gain(half, target, valid, left) == Approx(1.0).epsilon(1e-12));
  CHECK(experiment::field_gain(half, target, valid, uniform) < 0.9);
  // Invalid cells do not count, and no motion (or no weight, or no valid cell) gives NaN, not 0.
  auto valid_left = valid.clone();
  valid_left.narrow(3, 4, 4).fill_(false);
  CHECK(experiment::field_gain(half, target, valid_left, uniform) == Approx(1.0).epsilon(1e-12));
  CHECK(std::isnan(experiment::field_gain(target, torch::zeros_like(target), valid, uniform)));
  CHECK(std::isnan(experiment::field_gain(target, target, valid, torch::zeros_like(uniform))));
  CHECK(std::isnan(experiment::field_gain(target, target, torch::zeros_like(valid), uniform)));
}

TEST_CASE("the correspondence study refuses pairs without dense ground truth and sizes off the grid",
          "[experiment][correspondence]") {
  const auto opened = experiment::open_checkpoint_on_sequence(SFVO_SHIPPED_MODEL, "kitti-color",
                                                              sfvo::test::tiny_kitti().root, "00",
                                                              /*dense_ground_truth=*/false);
  CHECK_THROWS_WITH(experiment::study_correspondence_error(opened.network, *opened.pairs, 2, "kitti/00"),
                    Catch::Contains("kitti/00: pair 0 has no dense ground truth"));
  const auto divisor = std::to_string(opened.network->options().size_divisor());
  CHECK_THROWS_WITH(experiment::open_checkpoint_on_sequence(SFVO_SHIPPED_MODEL, "kitti-color",
                                                            sfvo::test::tiny_kitti().root, "00", true, 0, 100, 160),
                    Catch::Contains("expected an input size of positive multiples of " + divisor + ", got 160x100"));
  const auto resized = experiment::open_checkpoint_on_sequence(SFVO_SHIPPED_MODEL, "kitti-color",
                                                               sfvo::test::tiny_kitti().root, "00", true, 0, 96, 160);
  const auto study = experiment::study_correspondence_error(resized.network, *resized.pairs, 1, "kitti/00");
  CHECK(study.width == 160);
  CHECK(study.height == 96);
  CHECK(study.pairs == 1);
}
