// Behaviour at input sizes other than the fixtures', with the fixture weights.
#include <catch2/catch.hpp>

#include "sfvo/checkpoint/load_into.h"
#include "sfvo/checkpoint/state_dict.h"
#include "sfvo/core/error.h"
#include "sfvo/core/npy.h"
#include "sfvo/model/unimatch/unimatch.h"
#include "tests/support.h"

namespace {

sfvo::unimatch::UniMatch fixture_model(sfvo::unimatch::Task task) {
  sfvo::unimatch::UniMatchOptions options;
  options.task = task;
  sfvo::unimatch::UniMatch model(options);
  const auto path = sfvo::test::shared_path("fixtures/unimatch/" + sfvo::unimatch::to_string(task) + "/checkpoint.pth");
  sfvo::checkpoint::load_into(*model, sfvo::checkpoint::load_state_dict(path), path);
  model->eval();
  return model;
}

// Smooth random texture in [0, 255]: noise blurred so that 1/8-resolution features can localise it.
torch::Tensor texture(int64_t h, int64_t w, int64_t seed) {
  torch::manual_seed(seed);
  auto noise = torch::rand({1, 3, h / 4, w / 4});
  namespace F = torch::nn::functional;
  return F::interpolate(noise, F::InterpolateFuncOptions().size(std::vector<int64_t>{h, w}).mode(torch::kBilinear).align_corners(false)) * 255;
}

}  // namespace

TEST_CASE("outputs have the documented shapes at sizes other than the fixtures'", "[model][unimatch][sizes]") {
  torch::NoGradGuard no_grad;
  auto flow = fixture_model(sfvo::unimatch::Task::kFlow);
  auto stereo = fixture_model(sfvo::unimatch::Task::kStereo);
  for (auto [h, w] : std::vector<std::pair<int64_t, int64_t>>{{48, 112}, {96, 64}, {32, 32}}) {
    CAPTURE(h, w);
    const auto a = texture(h, w, 1), b = texture(h, w, 2);
    sfvo::unimatch::MatchRequest bidir;
    bidir.bidirectional = true;
    const auto f = flow->forward(a, b, bidir);
    CHECK(f.feature0.sizes() == torch::IntArrayRef({1, 128, h / 8, w / 8}));
    CHECK(f.propagated.sizes() == torch::IntArrayRef({2, 2, h / 8, w / 8}));
    CHECK(f.full_res.sizes() == torch::IntArrayRef({2, 2, h, w}));
    const auto s = stereo->forward(sfvo::unimatch::normalize_imagenet(a), sfvo::unimatch::normalize_imagenet(b));
    CHECK(s.propagated.sizes() == torch::IntArrayRef({1, 1, h / 8, w / 8}));
    CHECK(s.full_res.sizes() == torch::IntArrayRef({1, 1, h, w}));
    CHECK(s.matching.min().item<float>() >= 0.0f);
    CHECK(torch::isfinite(f.full_res).all().item<bool>());
    CHECK(torch::isfinite(s.full_res).all().item<bool>());
  }
}

TEST_CASE("sizes not divisible by 8 * attn_splits are rejected with the size in the message", "[model][unimatch][sizes]") {
  auto flow = fixture_model(sfvo::unimatch::Task::kFlow);
  const auto a = torch::zeros({1, 3, 40, 64});
  CHECK_THROWS_WITH(flow->forward(a, a), Catch::Contains("divisible by 16") && Catch::Contains("40x64"));
}

TEST_CASE("identical images give near-zero flow in both directions", "[model][unimatch][sizes]") {
  torch::NoGradGuard no_grad;
  auto flow = fixture_model(sfvo::unimatch::Task::kFlow);
  const auto a = texture(64, 128, 3);
  sfvo::unimatch::MatchRequest bidir;
  bidir.bidirectional = true;
  const auto out = flow->forward(a, a, bidir);
  CHECK(out.propagated.abs().max().item<float>() < 0.05f);  // 1/8 pixels
  CHECK(out.full_res.abs().max().item<float>() < 0.5f);     // pixels
}

TEST_CASE("identical stereo images give near-zero disparity", "[model][unimatch][sizes]") {
  torch::NoGradGuard no_grad;
  auto stereo = fixture_model(sfvo::unimatch::Task::kStereo);
  const auto a = sfvo::unimatch::normalize_imagenet(texture(64, 128, 3));
  const auto out = stereo->forward(a, a);
  CHECK(out.matching.abs().max().item<float>() < 0.05f);  // 1/8 pixels
  CHECK(out.full_res.abs().max().item<float>() < 0.5f);   // pixels
}

TEST_CASE("a horizontally shifted image gives the shift as flow and as disparity", "[model][unimatch][sizes]") {
  torch::NoGradGuard no_grad;
  const int64_t shift = 16;  // 2 cells at 1/8
  const auto wide = texture(64, 160 + shift, 4);
  using torch::indexing::Slice;
  const auto image0 = wide.index({Slice(), Slice(), Slice(), Slice(shift, shift + 160)}).contiguous();  // x + shift
  const auto image1 = wide.index({Slice(), Slice(), Slice(), Slice(0, 160)}).contiguous();
  // image0(x) = image1(x + shift): flow 0 -> 1 is +shift. For stereo, left = image1 and
  // right = image0: left(x) = right(x - shift), disparity +shift.
  const auto inner = [](const torch::Tensor& field) {  // skip the border cells without a match
    return field.index({Slice(), Slice(), Slice(2, -2), Slice(4, -4)});
  };
  auto flow = fixture_model(sfvo::unimatch::Task::kFlow);
  const auto f = flow->forward(image0, image1);
  CHECK(inner(f.matching).select(1, 0).median().item<float>() == Approx(shift / 8.0).margin(0.2));
  CHECK(inner(f.full_res).select(1, 0).median().item<float>() == Approx(shift).margin(1.5));
  CHECK(inner(f.full_res).select(1, 1).abs().median().item<float>() < 1.5f);

  // The fixture weights are random, not trained: global matching (feature similarity) finds the
  // shift, while the propagation and upsampling heads are untrained and blur it, so only the
  // matching stage is held to the shift here.
  auto stereo = fixture_model(sfvo::unimatch::Task::kStereo);
  const auto s = stereo->forward(sfvo::unimatch::normalize_imagenet(image1), sfvo::unimatch::normalize_imagenet(image0));
  CHECK(inner(s.matching).median().item<float>() == Approx(shift / 8.0).margin(0.2));
  CHECK(inner(s.full_res).median().item<float>() > 0.0f);
}

TEST_CASE("a loss on the 1/8 output and the features back-propagates finite gradients to every stage",
          "[model][unimatch]") {
  auto flow = fixture_model(sfvo::unimatch::Task::kFlow);
  flow->train();
  sfvo::unimatch::MatchRequest request;
  request.bidirectional = true;
  request.full_resolution = false;
  const auto out = flow->forward(texture(32, 48, 6), texture(32, 48, 7), request);
  (out.propagated.abs().mean() + out.feature0.pow(2).mean()).backward();
  for (const std::string name : {"backbone.conv1.weight", "transformer.layers.5.cross_attn_ffn.mlp.2.weight",
                                 "feature_flow_attn.k_proj.weight"}) {
    CAPTURE(name);
    const auto& grad = flow->named_parameters()[name].grad();
    REQUIRE(grad.defined());
    CHECK(torch::isfinite(grad).all().item<bool>());
    CHECK(grad.abs().sum().item<double>() > 0.0);
  }
  CHECK_FALSE(flow->named_parameters()["upsampler.0.weight"].grad().defined());  // not on this path
}

TEST_CASE("options validation names every violated field at once", "[model][unimatch]") {
  sfvo::unimatch::UniMatchOptions options;
  options.num_head = 2;
  options.attn_splits = 0;
  options.upsample_factor = 4;
  CHECK_THROWS_WITH(options.validate(), Catch::Contains("UniMatchOptions.num_head = 2 violates == 1") &&
                                            Catch::Contains("UniMatchOptions.attn_splits = 0") &&
                                            Catch::Contains("UniMatchOptions.upsample_factor = 4"));
  CHECK_THROWS_AS(sfvo::unimatch::UniMatch(options), sfvo::InputError);
  CHECK_NOTHROW(sfvo::unimatch::UniMatchOptions{}.validate());
}

TEST_CASE("a model without the upsampler has no upsampler keys and gives 1/8 outputs only", "[model][unimatch]") {
  sfvo::unimatch::UniMatchOptions options;
  options.with_upsampler = false;
  sfvo::unimatch::UniMatch model(options);
  for (const auto& item : model->named_parameters()) CHECK(item.key().rfind("upsampler.", 0) != 0);
  torch::NoGradGuard no_grad;
  const auto a = texture(32, 32, 8);
  sfvo::unimatch::MatchRequest request;
  request.full_resolution = false;
  const auto out = model->forward(a, a, request);
  CHECK(out.propagated.sizes() == torch::IntArrayRef({1, 2, 4, 4}));
  CHECK_FALSE(out.full_res.defined());
  CHECK_THROWS(model->forward(a, a));  // full resolution requested by default
}
