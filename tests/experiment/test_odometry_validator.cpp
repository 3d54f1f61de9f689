// The per-epoch odometry validation: its metrics, and a degenerate estimate that must not stop a run.
#include <catch2/catch.hpp>

#include <cmath>

#include "sfvo/dataset/open_sequence.h"
#include "sfvo/experiment/correspondence_error_study.h"
#include "sfvo/experiment/odometry_validator.h"
#include "sfvo/training/stop_signal.h"
#include "tests/dataset/synth_fixture.h"
#include "tests/model/sfvo_test_scene.h"

namespace {

std::vector<std::shared_ptr<const sfvo::dataset::StereoSequence>> tiny_sequences() {
  return {sfvo::dataset::open_sequence("kitti-color", sfvo::test::tiny_kitti().root, "00")};
}

// The same small random network in every test, in eval mode.
sfvo::model::SfvoNetwork seeded_network() {
  torch::manual_seed(3);
  sfvo::model::SfvoNetwork network(sfvo::test::tiny_network_options(), sfvo::PnpOptions{});
  network->eval();
  return network;
}

bool has(const sfvo::training::ValidationMetrics& metrics, const std::string& name) {
  for (const auto& [key, value] : metrics) {
    if (key == name) return true;
  }
  return false;
}

double value_of(const sfvo::training::ValidationMetrics& metrics, const std::string& name) {
  for (const auto& [key, value] : metrics) {
    if (key == name) return value;
  }
  FAIL("no metric " << name);
  return 0.0;
}

}  // namespace

TEST_CASE("a network whose weights are all zero yields a degenerate estimate that is reported, not thrown",
          "[experiment][validator]") {
  auto network = seeded_network();
  {
    // Every confidence logit at -1e4: no correspondence has weight, every pair is invalid and the
    // odometry keeps the identity, so the estimated positions span no plane.
    torch::NoGradGuard no_grad;
    for (auto& p : network->named_parameters()) {
      if (p.key().find("confidence.") == 0) p.value().zero_();
      if (p.key() == "confidence.forward_out.bias" || p.key() == "confidence.backward_out.bias") p.value().fill_(-1e4);
    }
  }
  sfvo::experiment::OdometryValidatorOptions options;
  options.max_frames = 4;
  sfvo::experiment::OdometryValidator validator(network, tiny_sequences(), options);
  sfvo::training::ValidationMetrics metrics;
  REQUIRE_NOTHROW(metrics = validator.validate(*network, 0, 0));
  CHECK(has(metrics, "kitti/00/degenerate"));
  CHECK_FALSE(has(metrics, "ate_m"));
}

TEST_CASE("the validator reports per-sequence and mean ATE and RPE of a working network", "[experiment][validator]") {
  auto network = seeded_network();
  sfvo::experiment::OdometryValidatorOptions options;
  options.max_frames = 4;
  sfvo::experiment::OdometryValidator validator(network, tiny_sequences(), options);
  const auto metrics = validator.validate(*network, 0, 0);
  for (const char* name : {"kitti/00/ate_m", "kitti/00/rpe_trans_m", "kitti/00/rpe_rot_deg", "ate_m"}) {
    CAPTURE(name);
    CHECK(has(metrics, name));
  }
  // Real numbers, not placeholders: an untrained network misses a moving camera by a positive,
  // finite amount, and with one sequence the mean is that sequence's figure. (Its steps may point
  // backwards: a step scale may be negative.)
  for (const auto& [key, value] : metrics) {
    CAPTURE(key, value);
    CHECK(std::isfinite(value));
    if (key.find("step_scale") == std::string::npos) CHECK(value >= 0.0);
  }
  CHECK(value_of(metrics, "kitti/00/ate_m") > 0.0);
  CHECK(value_of(metrics, "kitti/00/rpe_trans_m") > 0.0);
  CHECK(value_of(metrics, "ate_m") == value_of(metrics, "kitti/00/ate_m"));
  // No correspondence_samples: no correspondence errors, although the sequence has the ground truth.
  CHECK_FALSE(has(metrics, "kitti/00/epe/flow_fwd"));
  CHECK_FALSE(has(metrics, "epe_zero/stereo_t"));
}

TEST_CASE("on sfvo_synth data the validator also reports the correspondence errors of the study",
          "[experiment][validator][correspondence]") {
  auto network = seeded_network();
  sfvo::experiment::OdometryValidatorOptions options;
  options.max_frames = 4;
  sfvo::dataset::SampleOptions samples;
  samples.width = 160;
  samples.height = 96;
  options.correspondence_samples = samples;
  const auto sequences = tiny_sequences();
  sfvo::experiment::OdometryValidator validator(network, sequences, options);
  const auto metrics = validator.validate(*network, 0, 0);

  // The same figures as sfvo_correspondence_error over the pairs the odometry runs (3 of 4 frames).
  const sfvo::dataset::StereoPairDataset pairs(sequences, samples);
  const auto study = sfvo::experiment::study_correspondence_error(network, pairs, 3, "kitti/00");
  REQUIRE(study.fields.size() == 6);  // the three fields, and each before the propagation
  for (const auto& field : study.fields) {
    CAPTURE(field.field);
    CHECK(value_of(metrics, "kitti/00/epe/" + field.field) == Approx(field.mean).epsilon(1e-6));
    CHECK(value_of(metrics, "kitti/00/epe_zero/" + field.field) == Approx(field.zero_mean).epsilon(1e-6));
    CHECK(value_of(metrics, "epe/" + field.field) == value_of(metrics, "kitti/00/epe/" + field.field));
    CHECK(value_of(metrics, "kitti/00/gain/" + field.field) == Approx(field.gain).epsilon(1e-6));
    CHECK(value_of(metrics, "gain/" + field.field) == value_of(metrics, "kitti/00/gain/" + field.field));
    // A zero field's error is the ground truth's mean length: the tiny sequence's camera moves and
    // its disparity is positive, so every one is well above 0.
    CHECK(field.zero_mean > 0.1);
  }
  CHECK(has(metrics, "ate_m"));
  // The step scale of the validation trajectory, as sfvo_eval reports it (a moving camera: defined).
  CHECK(has(metrics, "kitti/00/step_scale"));
  CHECK(value_of(metrics, "step_scale") == value_of(metrics, "kitti/00/step_scale"));
}

TEST_CASE("a stop request cuts the validation short", "[experiment][validator]") {
  auto network = seeded_network();
  sfvo::experiment::OdometryValidatorOptions options;
  options.max_frames = 4;
  sfvo::experiment::OdometryValidator validator(network, tiny_sequences(), options);
  sfvo::training::request_stop();
  const auto metrics = validator.validate(*network, 0, 0);
  sfvo::training::clear_stop_request();
  CHECK(metrics.empty());
  CHECK(has(validator.validate(*network, 0, 0), "ate_m"));
}
