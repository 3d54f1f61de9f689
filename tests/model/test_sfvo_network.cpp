// The SFVO network: shapes, the coupled and shared variants, the official-weight import, and the
// gradient of the full loss reaching every parameter group.
#include <catch2/catch.hpp>

#include <map>

#include "sfvo/core/error.h"
#include "sfvo/core/npy.h"
#include "sfvo/core/torch_compat.h"
#include "sfvo/model/sfvo_network.h"
#include "sfvo/model/sfvo_objective.h"
#include "sfvo/model/unimatch_import.h"
#include "tests/model/sfvo_test_scene.h"
#include "tests/support.h"

using sfvo::model::SfvoNetwork;

namespace {

bool finite(const torch::Tensor& t) { return torch::isfinite(t).all().item<bool>(); }

std::string fixture_checkpoint(const std::string& task) {
  return sfvo::test::shared_path("fixtures/unimatch/" + task + "/checkpoint.pth");
}

}  // namespace

TEST_CASE("SFVO network maps two stereo frames to 1/8 fields, four confidence maps and a pose", "[model][sfvo]") {
  torch::manual_seed(3);
  SfvoNetwork net(sfvo::test::tiny_network_options(), sfvo::PnpOptions{});
  auto scene = sfvo::test::plane_scene(64, 128, 8.0, 0.5, 1);
  const auto out = net->forward(scene.inputs);
  for (const auto& t : {out.disparity_t, out.disparity_t1}) CHECK(t.sizes() == torch::IntArrayRef({1, 1, 8, 16}));
  for (const auto& t : {out.flow_forward, out.flow_backward}) CHECK(t.sizes() == torch::IntArrayRef({1, 2, 8, 16}));
  const auto& c = out.confidence;
  for (const auto& m : {c.rotation_forward, c.translation_forward, c.rotation_backward, c.translation_backward}) {
    REQUIRE(m.defined());
    CHECK(m.sizes() == torch::IntArrayRef({1, 1, 8, 16}));
    CHECK(m.min().item<float>() > 0.0f);
    CHECK(m.max().item<float>() < 1.0f);
  }
  CHECK(out.correspondences.forward.points.sizes() == torch::IntArrayRef({1, 128, 3}));
  CHECK(out.pose.R_next_cur.sizes() == torch::IntArrayRef({1, 3, 3}));
  CHECK(finite(out.pose.R_next_cur));
  CHECK(finite(out.pose.t_next_cur));
  // The 1/8 intrinsics keep pixel centres: cx = 63.5 at 128 columns is 7.5 at 16.
  CHECK(out.intrinsics[0][2].item<float>() == Approx(7.5f));
  CHECK(out.intrinsics[0][0].item<float>() == Approx(0.8f * 128 / 8));
  // Each direction's points come from its own frame's disparity, Z = fx·b/d at 1/8 (a network that
  // used frame t's disparity for both, or the full-resolution fx, would miss this).
  const double fx_b = out.intrinsics[0][0].item<double>() * scene.inputs.baseline_m[0].item<double>();
  const struct {
    const sfvo::DenseDirection& direction;
    torch::Tensor disparity;
  } directions[] = {{out.correspondences.forward, out.disparity_t}, {out.correspondences.backward, out.disparity_t1}};
  CHECK_FALSE(torch::allclose(out.disparity_t, out.disparity_t1));
  for (const auto& d : directions) {
    const auto valid = d.direction.valid.flatten().to(torch::kBool);
    REQUIRE(valid.sum().item<int64_t>() > 0);
    const auto Z = d.direction.points[0].select(1, 2).to(torch::kFloat64).index({valid});
    const auto expected = fx_b / d.disparity.flatten().to(torch::kFloat64).index({valid});
    CHECK(sfvo::test::relative_error(Z, expected) < 1e-5);
  }
}

TEST_CASE("the depth prior gives far points rotation weight and near points translation weight", "[model][sfvo]") {
  sfvo::model::ConfidenceHeadOptions options;
  options.d_model = 16;
  options.num_heads = 2;
  options.ffn_dim = 16;
  options.encoder_layers = options.decoder_layers = 1;
  sfvo::model::ConfidenceHead head(options, 8, 8, 2);
  sfvo::model::FrameEvidence frame;
  frame.stereo_features = torch::zeros({1, 8, 2, 2});
  frame.flow_features = torch::zeros({1, 8, 2, 2});
  frame.flow = torch::zeros({1, 2, 2, 2});
  frame.disparity = torch::ones({1, 1, 2, 2});
  // Depths 2, 8, 8, 32 m: median log depth is log 8.
  frame.log_depth = torch::log(torch::tensor({2.0f, 8.0f, 8.0f, 32.0f})).view({1, 1, 2, 2});
  frame.valid = torch::ones({1, 1, 2, 2});
  const auto maps = head->forward(frame, frame);
  const auto r = maps.rotation_forward.flatten(), t = maps.translation_forward.flatten();
  // Far point: rotation weight up, translation weight down; the opposite for the near point.
  CHECK(r[3].item<float>() > r[1].item<float>() + 0.3f);
  CHECK(t[3].item<float>() < t[1].item<float>() - 0.3f);
  CHECK(r[0].item<float>() < r[1].item<float>() - 0.3f);
  CHECK(t[0].item<float>() > t[1].item<float>() + 0.3f);
  // The log maps (loss.reference_form = "log_weight") are the maps' logs, from the same logits.
  for (const auto& [map, log_map] : {std::pair{maps.rotation_forward, maps.log_rotation_forward},
                                     std::pair{maps.translation_forward, maps.log_translation_forward},
                                     std::pair{maps.rotation_backward, maps.log_rotation_backward},
                                     std::pair{maps.translation_backward, maps.log_translation_backward}}) {
    REQUIRE(log_map.defined());
    CHECK(torch::allclose(log_map, map.log(), 1e-5, 1e-6));
  }
}

TEST_CASE("the coupled solver switch gives one confidence map per direction", "[model][sfvo]") {
  sfvo::PnpOptions coupled;
  coupled.mode = sfvo::PnpMode::kCoupled;
  SfvoNetwork net(sfvo::test::tiny_network_options(), coupled);
  const auto out = net->forward(sfvo::test::plane_scene(32, 64, 8.0, 0.5, 2).inputs);
  CHECK(out.confidence.rotation_forward.defined());
  CHECK_FALSE(out.confidence.translation_forward.defined());
  CHECK_FALSE(out.confidence.translation_backward.defined());
  CHECK(out.confidence.log_rotation_forward.defined());
  CHECK_FALSE(out.confidence.log_translation_forward.defined());
  for (const auto& p : net->named_parameters()) {
    if (p.key() == "confidence.forward_out.weight") CHECK(p.value().size(0) == 1);
  }
}

TEST_CASE("a shared UniMatch has only the flow model's weights", "[model][sfvo]") {
  auto options = sfvo::test::tiny_network_options();
  SfvoNetwork separate(options, sfvo::PnpOptions{});
  options.share_unimatch = true;
  SfvoNetwork shared(options, sfvo::PnpOptions{});
  size_t stereo_keys = 0;
  for (const auto& p : separate->named_parameters()) stereo_keys += p.key().rfind("stereo.", 0) == 0;
  CHECK(stereo_keys > 0);
  for (const auto& p : shared->named_parameters()) CHECK(p.key().rfind("stereo.", 0) != 0);
  CHECK(shared->named_parameters().size() + stereo_keys == separate->named_parameters().size());
  CHECK(shared->unimatch_prefixes() == std::vector<std::string>{"flow."});
  const auto out = shared->forward(sfvo::test::plane_scene(32, 64, 8.0, 0.5, 2).inputs);
  CHECK(finite(out.disparity_t));
}

TEST_CASE("official UniMatch checkpoints load into the network without their upsampler", "[model][sfvo]") {
  SfvoNetwork net(sfvo::model::SfvoNetworkOptions{}, sfvo::PnpOptions{});
  sfvo::model::load_unimatch_weights(*net, fixture_checkpoint("stereo"), fixture_checkpoint("flow"));
  // The imported models reproduce the official outputs at 1/8 (the fixtures' random weights).
  net->eval();
  torch::NoGradGuard no_grad;
  auto fixture = [](const std::string& task, const std::string& name) {
    return sfvo::read_npy(sfvo::test::shared_path("fixtures/unimatch/" + task + "/" + name + ".npy"));
  };
  sfvo::unimatch::MatchRequest eighth;
  eighth.full_resolution = false;
  eighth.task = sfvo::unimatch::Task::kStereo;
  const auto stereo = net->stereo_model()->forward(fixture("stereo", "model_input0"), fixture("stereo", "model_input1"), eighth);
  CHECK(sfvo::test::max_abs_diff(stereo.propagated, fixture("stereo", "propagated_1_8")) < sfvo::test::kUniMatchEighthTolerance);
  eighth.task = sfvo::unimatch::Task::kFlow;
  eighth.bidirectional = true;
  const auto flow = net->flow_model()->forward(fixture("flow", "image0"), fixture("flow", "image1"), eighth);
  CHECK(sfvo::test::max_abs_diff(flow.propagated, fixture("flow", "propagated_1_8")) < sfvo::test::kUniMatchEighthTolerance);

  auto options = sfvo::model::SfvoNetworkOptions{};
  options.flow.num_transformer_layers = 2;
  SfvoNetwork wrong(options, sfvo::PnpOptions{});
  CHECK_THROWS_AS(sfvo::model::load_unimatch_weights(*wrong, fixture_checkpoint("stereo"), fixture_checkpoint("flow")),
                  sfvo::InputError);
  CHECK_THROWS_WITH(sfvo::model::load_unimatch_weights(*wrong, fixture_checkpoint("stereo"), fixture_checkpoint("flow")),
                    Catch::Contains("flow/checkpoint.pth") && Catch::Contains("transformer.layers.2"));
}

TEST_CASE("the supervised loss sends a finite non-zero gradient to every parameter group", "[model][sfvo][loss]") {
  torch::manual_seed(11);
  SfvoNetwork net(sfvo::test::tiny_network_options(), sfvo::PnpOptions{});
  auto scene = sfvo::test::plane_scene(64, 128, 6.0, 0.4, 3);
  const auto out = net->forward(scene.inputs);
  const auto terms = sfvo::model::supervised_loss(scene.inputs, out, scene.T_next_cur);
  REQUIRE(finite(terms.total));
  for (const char* name : {"corr/flow_fwd", "corr/stereo_t", "trans", "rot", "conf/fwd/trans", "conf/bwd/rot"})
    CHECK(terms.term(name).item<double>() > 0.0);
  terms.total.backward();
  std::map<std::string, double> group_norm;
  std::vector<std::string> non_finite;
  for (const auto& p : net->named_parameters()) {
    const std::string group = p.key().substr(0, p.key().find('.'));
    const auto& g = p.value().grad();
    if (!g.defined()) continue;
    if (!finite(g)) non_finite.push_back(p.key());
    group_norm[group] += g.pow(2).sum().item<double>();
  }
  CHECK(non_finite.empty());
  for (const char* group : {"stereo", "flow", "confidence"}) {
    CAPTURE(group);
    CHECK(group_norm[group] > 0.0);
  }
  // Each sub-block of the head learns: the encoder (forward maps) and the decoder (backward maps).
  for (const auto& p : net->named_parameters()) {
    const auto& key = p.key();
    if (key.rfind("confidence.encoder.0.", 0) == 0 || key.rfind("confidence.decoder.0.cross", 0) == 0 ||
        key == "confidence.depth_prior_scale") {
      CAPTURE(key);
      REQUIRE(p.value().grad().defined());
      CHECK(p.value().grad().abs().sum().item<double>() > 0.0);
    }
  }
}

TEST_CASE("the log-weight reference form swaps the reference terms of the network's loss and nothing else",
          "[model][sfvo][loss]") {
  torch::manual_seed(11);
  SfvoNetwork net(sfvo::test::tiny_network_options(), sfvo::PnpOptions{});
  auto scene = sfvo::test::plane_scene(64, 128, 6.0, 0.4, 3);
  const auto out = net->forward(scene.inputs);
  const auto paper = sfvo::model::supervised_loss(scene.inputs, out, scene.T_next_cur);
  sfvo::loss::SfvoLossOptions options;
  options.confidence.reference_form = sfvo::loss::ReferenceForm::kLogWeight;
  const auto log_form = sfvo::model::supervised_loss(scene.inputs, out, scene.T_next_cur, options);
  double expected = paper.total.item<double>();
  for (const char* direction : {"fwd", "bwd"}) {
    for (const char* kind : {"t", "r"}) {
      const std::string ref = std::string("conf/") + direction + "/ref_" + kind;
      const std::string logref = std::string("conf/") + direction + "/logref_" + kind;
      CAPTURE(ref);
      // The same recorded value; the log term is ≥ the paper's (log(m/w) ≥ 1 - w/m, times m).
      CHECK(log_form.term(ref).item<double>() == Approx(paper.term(ref).item<double>()).epsilon(1e-6));
      CHECK(log_form.term(logref).item<double>() >= paper.term(ref).item<double>() - 1e-7);
      expected += log_form.term(logref).item<double>() - paper.term(ref).item<double>();
    }
  }
  CHECK(log_form.total.item<double>() == Approx(expected).epsilon(1e-6));
}

TEST_CASE("inputs of the wrong shape are rejected naming the input", "[model][sfvo]") {
  SfvoNetwork net(sfvo::test::tiny_network_options(), sfvo::PnpOptions{});
  auto scene = sfvo::test::plane_scene(32, 64, 8.0, 0.5, 2);
  auto bad = scene.inputs;
  bad.right_t1 = bad.right_t1.narrow(3, 0, 48);
  CHECK_THROWS_WITH(net->forward(bad), Catch::Contains("right_t1"));
  bad = scene.inputs;
  bad.intrinsics = torch::ones({1, 3});
  CHECK_THROWS_WITH(net->forward(bad), Catch::Contains("intrinsics"));
  bad = scene.inputs;
  bad.left_t = torch::zeros({1, 3, 40, 64});
  bad.right_t = bad.left_t1 = bad.right_t1 = bad.left_t;
  CHECK_THROWS_WITH(net->forward(bad), Catch::Contains("multiples of 16"));
}

TEST_CASE("reusing each frame's stereo gives the poses of the full forward pass", "[model][sfvo]") {
  torch::manual_seed(5);
  SfvoNetwork net(sfvo::test::tiny_network_options(), sfvo::PnpOptions{});
  net->eval();
  torch::NoGradGuard no_grad;
  auto scene = sfvo::test::plane_scene(64, 128, 6.0, 0.4, 8);
  const auto full = net->forward(scene.inputs);
  const auto t = net->match_stereo(scene.inputs.left_t, scene.inputs.right_t);
  const auto t1 = net->match_stereo(scene.inputs.left_t1, scene.inputs.right_t1);
  auto without_right = scene.inputs;
  without_right.right_t = without_right.right_t1 = torch::Tensor();
  const auto reused = net->forward_with_stereo(without_right, t, t1);
  CHECK(sfvo::test::max_abs_diff(reused.disparity_t1, full.disparity_t1) < 1e-4);
  CHECK(sfvo::test::max_abs_diff(reused.pose.R_next_cur, full.pose.R_next_cur) < 1e-5);
  CHECK(sfvo::test::max_abs_diff(reused.pose.t_next_cur, full.pose.t_next_cur) < 1e-5);
  CHECK_THROWS_WITH(net->forward_with_stereo(without_right, t, {t1.disparity.narrow(3, 0, 8), t1.features}),
                    Catch::Contains("stereo_t1"));
}

TEST_CASE("reusing the previous pair's flow features gives the flow and poses of the full pass", "[model][sfvo]") {
  torch::manual_seed(6);
  SfvoNetwork net(sfvo::test::tiny_network_options(), sfvo::PnpOptions{});
  net->eval();
  torch::NoGradGuard no_grad;
  auto scene = sfvo::test::plane_scene(64, 128, 6.0, 0.4, 8);
  const auto full = net->forward(scene.inputs);
  // What the previous pair returned for its left t+1, which is this pair's left t.
  auto cached = scene.inputs;
  cached.flow_features_t = net->flow_features(scene.inputs.left_t);
  const auto reused = net->forward(cached);
  REQUIRE(reused.flow_features_t1.sizes() == cached.flow_features_t.sizes());
  CHECK(sfvo::test::max_abs_diff(reused.flow_forward, full.flow_forward) < 1e-4);
  CHECK(sfvo::test::max_abs_diff(reused.flow_backward, full.flow_backward) < 1e-4);
  CHECK(sfvo::test::max_abs_diff(reused.pose.t_next_cur, full.pose.t_next_cur) < 1e-5);
  // The features it returns for left t+1 are the ones a pass starting there would compute.
  CHECK(sfvo::test::max_abs_diff(reused.flow_features_t1, net->flow_features(scene.inputs.left_t1)) < 1e-5);
  // Features of another image change the flow: the cache is used, not ignored.
  cached.flow_features_t = net->flow_features(scene.inputs.left_t1);
  CHECK(sfvo::test::max_abs_diff(net->forward(cached).flow_forward, full.flow_forward) > 1e-2);
  cached.flow_features_t = cached.flow_features_t.narrow(3, 0, 4);
  CHECK_THROWS_WITH(net->forward(cached), Catch::Contains("image0_features"));
}

TEST_CASE("under bf16 autocast the head gives float32 maps near the fp32 ones, and a finite pose", "[model][sfvo][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  at::globalContext().setAllowTF32CuBLAS(false);
  at::globalContext().setAllowTF32CuDNN(false);
  torch::manual_seed(11);
  const torch::Device cuda(torch::kCUDA, 0);
  for (const bool coupled : {false, true}) {
    CAPTURE(coupled);
    sfvo::PnpOptions solver;
    if (coupled) solver.mode = sfvo::PnpMode::kCoupled;
    SfvoNetwork net(sfvo::test::tiny_network_options(), solver);
    net->eval();
    net->to(cuda);
    torch::NoGradGuard no_grad;
    auto scene = sfvo::test::plane_scene(64, 128, 6.0, 0.4, 12);
    auto& in = scene.inputs;
    for (auto* t : {&in.left_t, &in.right_t, &in.left_t1, &in.right_t1, &in.intrinsics, &in.baseline_m, &in.R_init, &in.t_init})
      if (t->defined()) *t = t->to(cuda);  // the scene leaves the warm start to the network
    const auto ref = net->forward(in);
    sfvo::model::SfvoOutput low_out;
    {
      sfvo::compat::CudaAutocastGuard autocast(torch::kBFloat16);
      low_out = net->forward(in);
    }
    const auto& low = low_out.confidence;
    for (const auto* m : {&low.rotation_forward, &low.translation_forward, &low.rotation_backward, &low.translation_backward}) {
      if (!m->defined()) continue;  // coupled: one map per direction
      CHECK(m->scalar_type() == torch::kFloat32);  // the solver's weights
      CHECK(torch::isfinite(*m).all().item<bool>());
    }
    const double maps = sfvo::test::max_abs_diff(low.rotation_forward, ref.confidence.rotation_forward);
    INFO("bf16 - fp32: rotation map " << maps);
    CHECK(maps < 0.05);
    CHECK(low_out.pose.R_next_cur.scalar_type() == torch::kFloat32);
    CHECK(torch::isfinite(low_out.pose.t_next_cur).all().item<bool>());
  }
}
