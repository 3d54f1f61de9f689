// The model that ships in models/: it loads through the inference loader, and its stereo on a
// freshly rendered synthetic pair is that of a trained network (an untrained or wrongly loaded one
// misses the bound by an order of magnitude).
#include <catch2/catch.hpp>

#include <cstdlib>

#include "sfvo/dataset/open_sequence.h"
#include "sfvo/dataset/samples.h"
#include "sfvo/dataset/synthetic/synth_options.h"
#include "sfvo/deploy/export.h"
#include "sfvo/loss/flow_supervision.h"
#include "sfvo/pipeline/model_file.h"
#include "tests/support.h"

namespace {

std::string shipped_model_path() {
  const char* override_path = std::getenv("SFVO_SHIPPED_MODEL");
  return override_path != nullptr ? override_path : SFVO_SHIPPED_MODEL;
}

}  // namespace

TEST_CASE("the shipped model loads and its stereo is a trained network's on a new synthetic pair",
          "[deploy][shipped]") {
  const std::string path = shipped_model_path();
  auto model = sfvo::pipeline::load_sfvo_model(path, torch::kCPU);
  CHECK(model.input_width == 640);
  CHECK(model.input_height == 192);
  CHECK(model.solver_mode == sfvo::PnpMode::kDecoupled);
  for (const auto& p : model.module.named_parameters()) CHECK(p.value.scalar_type() == torch::kFloat);

  // A KITTI-layout pair at the model's size with a seed no training config uses.
  sfvo::dataset::synthetic::SynthOptions synth;
  synth.layout = "kitti";
  synth.frames = 3;
  synth.seed = 4242;
  synth.width = 640;
  synth.height = 192;
  synth.threads = 2;
  synth.out_dir = sfvo::test::make_temp_dir("sfvo_shipped");
  sfvo::dataset::synthetic::generate_sequence(synth);
  std::shared_ptr<const sfvo::dataset::StereoSequence> sequence =
      sfvo::dataset::open_sequence("kitti-color", synth.out_dir, "00");
  sfvo::dataset::SampleOptions samples;
  samples.width = 640;
  samples.height = 192;
  const auto batch = sfvo::dataset::collate({sfvo::dataset::StereoPairDataset({sequence}, samples).get(0, 0)});

  torch::NoGradGuard no_grad;
  const auto out = model.module
                       .forward({batch.left, batch.right, batch.left_next, batch.right_next, batch.intrinsics,
                                 batch.baseline_m, torch::eye(3).unsqueeze(0), torch::zeros({1, 3})})
                       .toTupleRef()
                       .elements();
  const auto disparity = out[3].toTensor();  // [1, 1, 24, 80], 1/8 pixels
  const auto target = sfvo::loss::reduce_field(batch.disparity, batch.disparity_valid, 8);
  const double epe = sfvo::loss::end_point_error(disparity, target.values, target.valid).item<double>();
  CAPTURE(path, epe);
  // Measured on this pair: 0.121 (the model shipped in session 39, at 640x192, whose 1/8 cells
  // are half as wide as the earlier models': 0.060 in their units). At 320x96: 0.070 (session
  // 38's), 0.14 (session 30's), 0.22 (session 5's), 0.94 (session 3's), 5.08 (the untrained
  // network of its config, exported the same way).
  CHECK(epe < 0.25);
  // The pose, against standing still (the warm start it was given): the pair moves about 0.8 m.
  const auto t = out[1].toTensor().to(torch::kFloat64).view({3});
  const auto t_true = batch.T_next_cur[0].slice(0, 0, 3).select(1, 3);
  const double error_m = (t - t_true).norm().item<double>();
  const double motion_m = t_true.norm().item<double>();
  CAPTURE(t, t_true, error_m, motion_m);
  // Measured: 0.015 m off a 0.775 m motion (session 38's model: 0.035 m, session 30's 0.280 m,
  // session 5's 0.278 m); a broken pose path that returns its warm start is off by the whole motion.
  CHECK(motion_m > 0.5);
  CHECK(error_m < 0.1 * motion_m);
}

TEST_CASE("the shipped model computes what its network computes, and exports again to the same", "[deploy][shipped]") {
  // An export traced before the shifted-window labels were traceable ran the second transformer
  // layer's windows unmasked: its stereo missed the network's by 10-30 % on trained weights.
  const std::string path = shipped_model_path();
  std::string config_json;
  auto network = sfvo::deploy::network_from_checkpoint(path, &config_json);
  network->eval();
  CHECK(config_json.find("\"model\"") != std::string::npos);
  const auto shipped = sfvo::pipeline::load_sfvo_model(path, torch::kCPU);
  sfvo::deploy::ExportOptions options;
  options.height = shipped.input_height;
  options.width = shipped.input_width;
  options.config_json = config_json;
  const auto again = sfvo::deploy::export_network(network, options);

  torch::manual_seed(77);
  const auto left = torch::rand({1, 3, options.height, options.width}) * 255.0;
  const auto right = torch::roll(left, {-3}, {3});
  torch::NoGradGuard no_grad;
  const auto expected = network->match_stereo(left, right);
  for (const auto& [name, module] : {std::pair{"shipped", shipped.module}, std::pair{"exported again", again}}) {
    CAPTURE(name);
    const auto got = module.get_method("stereo")({left, right}).toTupleRef().elements();
    CHECK(sfvo::test::relative_error(got[0].toTensor(), expected.disparity) < 1e-4);
    CHECK(sfvo::test::relative_error(got[1].toTensor(), expected.features) < 1e-4);
  }
}

TEST_CASE("an export made before `frame` existed still runs through the odometry's network", "[deploy][shipped]") {
  // The model shipped until session 30 predates `frame` and `frame_pair_problem` (the same file,
  // kept as test data): the runtime keeps to `stereo` and `pair_problem` for it, and the flow
  // backbone runs in the pair as it did.
  const auto shipped = sfvo::pipeline::load_sfvo_model(SFVO_EXPORT_BEFORE_FRAME, torch::kCPU);
  REQUIRE_FALSE(shipped.module.find_method("frame").has_value());
  auto module = shipped.module;
  auto network = sfvo::pipeline::torchscript_network(shipped);
  torch::manual_seed(78);
  const auto left_t = torch::rand({1, 3, shipped.input_height, shipped.input_width}) * 255.0;
  const auto right_t = torch::roll(left_t, {-3}, {3});
  const auto left_t1 = torch::roll(left_t, {2}, {3}), right_t1 = torch::roll(left_t1, {-3}, {3});
  const double f = static_cast<double>(shipped.input_width);
  sfvo::pipeline::NetworkInputs in;
  in.left_t = left_t;
  in.right_t = right_t;
  in.left_t1 = left_t1;
  in.right_t1 = right_t1;
  in.intrinsics = torch::tensor({f, f, f / 2, shipped.input_height / 2.0}).view({1, 4});
  in.baseline_m = torch::full({1}, 0.5);
  in.R_init = torch::eye(3).unsqueeze(0);
  in.t_init = torch::zeros({1, 3});
  torch::NoGradGuard no_grad;
  const auto t = network->stereo(left_t, right_t), t1 = network->stereo(left_t1, right_t1);
  CHECK_FALSE(t.flow_features.defined());
  const auto fields = network->pair(in, t, t1);
  const auto traced = module.get_method("pair")({left_t, left_t1, t.disparity, t.features, t1.disparity, t1.features,
                                                 in.intrinsics, in.baseline_m, in.R_init, in.t_init})
                          .toTupleRef()
                          .elements();
  CHECK(sfvo::test::relative_error(fields.flow_forward, traced[5].toTensor()) < 1e-6);
  CHECK(sfvo::test::relative_error(fields.t_next_cur, traced[1].toTensor()) < 1e-5);
}
