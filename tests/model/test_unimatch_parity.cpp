// Parity of the LibTorch UniMatch with the official implementation, on the shared fixtures
// (../shared/fixtures/unimatch, made with the official code: see its README).
#include <catch2/catch.hpp>

#include "sfvo/checkpoint/load_into.h"
#include "sfvo/checkpoint/state_dict.h"
#include "sfvo/core/npy.h"
#include "sfvo/model/unimatch/unimatch.h"
#include "tests/support.h"

namespace {

using sfvo::test::unimatch_fixture;
using sfvo::unimatch::Task;

sfvo::unimatch::UniMatch load_fixture_model(const std::string& task) {
  sfvo::unimatch::UniMatchOptions options;
  options.task = sfvo::unimatch::task_from_string(task);
  sfvo::unimatch::UniMatch model(options);
  const auto path = unimatch_fixture(task, "checkpoint.pth");
  sfvo::checkpoint::load_into(*model, sfvo::checkpoint::load_state_dict(path), path);
  model->eval();
  return model;
}

}  // namespace

TEST_CASE("the flow model reproduces every stage of the official implementation", "[model][unimatch][parity]") {
  auto model = load_fixture_model("flow");
  torch::NoGradGuard no_grad;
  const auto image0 = sfvo::read_npy(unimatch_fixture("flow", "model_input0.npy"));
  const auto image1 = sfvo::read_npy(unimatch_fixture("flow", "model_input1.npy"));
  sfvo::unimatch::MatchRequest request;
  request.bidirectional = true;
  const auto out = model->forward(image0, image1, request);

  CHECK(sfvo::test::max_abs_diff(out.backbone_features, sfvo::read_npy(unimatch_fixture("flow", "backbone_features.npy"))) < 1e-3);
  CHECK(sfvo::test::max_abs_diff(out.feature0, sfvo::read_npy(unimatch_fixture("flow", "transformer_feature0.npy"))) < 1e-3);
  CHECK(sfvo::test::max_abs_diff(out.feature1, sfvo::read_npy(unimatch_fixture("flow", "transformer_feature1.npy"))) < 1e-3);
  CHECK(sfvo::test::max_abs_diff(out.matching, sfvo::read_npy(unimatch_fixture("flow", "matching_1_8.npy"))) < sfvo::test::kUniMatchEighthTolerance);
  CHECK(sfvo::test::max_abs_diff(out.propagated, sfvo::read_npy(unimatch_fixture("flow", "propagated_1_8.npy"))) < sfvo::test::kUniMatchEighthTolerance);
  CHECK(sfvo::test::max_abs_diff(out.full_res, sfvo::read_npy(unimatch_fixture("flow", "final_full_res.npy"))) < 1e-2);
}

TEST_CASE("the stereo model reproduces every stage of the official implementation", "[model][unimatch][parity]") {
  auto model = load_fixture_model("stereo");
  torch::NoGradGuard no_grad;
  const auto left = sfvo::read_npy(unimatch_fixture("stereo", "model_input0.npy"));
  const auto right = sfvo::read_npy(unimatch_fixture("stereo", "model_input1.npy"));
  const auto out = model->forward(left, right);

  CHECK(sfvo::test::max_abs_diff(out.backbone_features, sfvo::read_npy(unimatch_fixture("stereo", "backbone_features.npy"))) < 1e-3);
  CHECK(sfvo::test::max_abs_diff(out.feature0, sfvo::read_npy(unimatch_fixture("stereo", "transformer_feature0.npy"))) < 1e-3);
  CHECK(sfvo::test::max_abs_diff(out.feature1, sfvo::read_npy(unimatch_fixture("stereo", "transformer_feature1.npy"))) < 1e-3);
  CHECK(sfvo::test::max_abs_diff(out.matching, sfvo::read_npy(unimatch_fixture("stereo", "matching_1_8.npy"))) < sfvo::test::kUniMatchEighthTolerance);
  CHECK(sfvo::test::max_abs_diff(out.propagated, sfvo::read_npy(unimatch_fixture("stereo", "propagated_1_8.npy"))) < sfvo::test::kUniMatchEighthTolerance);
  CHECK(sfvo::test::max_abs_diff(out.full_res.squeeze(1), sfvo::read_npy(unimatch_fixture("stereo", "final_full_res.npy"))) < 1e-2);
}

TEST_CASE("stereo normalisation of the fixture images gives the fixture's model input", "[model][unimatch]") {
  const auto image = sfvo::read_npy(unimatch_fixture("stereo", "image0.npy"));
  const auto expected = sfvo::read_npy(unimatch_fixture("stereo", "model_input0.npy"));
  CHECK(sfvo::test::max_abs_diff(sfvo::unimatch::normalize_imagenet(image), expected) < 1e-5);
}

TEST_CASE("the module's parameter names are exactly the official checkpoint's keys", "[model][unimatch]") {
  for (const std::string task : {"flow", "stereo"}) {
    sfvo::unimatch::UniMatchOptions options;
    options.task = sfvo::unimatch::task_from_string(task);
    sfvo::unimatch::UniMatch model(options);
    const auto state = sfvo::checkpoint::load_state_dict(unimatch_fixture(task, "checkpoint.pth"));
    std::vector<std::string> expected, actual;
    for (const auto& entry : state.entries) expected.push_back(entry.first);
    for (const auto& item : model->named_parameters()) actual.push_back(item.key());
    std::sort(expected.begin(), expected.end());
    std::sort(actual.begin(), actual.end());
    CHECK(actual == expected);
  }
}
