// TorchScript export: the traced module against the C++ network, from C++ and from Python.
#include <ATen/Context.h>
#include <catch2/catch.hpp>

#include <torch/csrc/jit/ir/constants.h>
#include <torch/script.h>

#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>

#include "sfvo/core/error.h"
#include "sfvo/core/npy.h"
#include "sfvo/core/zip_checksums.h"
#include "sfvo/deploy/export.h"
#include "sfvo/pipeline/model_file.h"
#include "sfvo/training/checkpoint.h"
#include "tests/model/sfvo_test_scene.h"
#include "tests/support.h"

namespace {

constexpr int64_t kH = 64, kW = 128;
constexpr int64_t kUniMatchLayers = 2;  // see perturbed_network

using sfvo::test::relative_error;

// A network with every weight moved off its initialisation, so that each one matters.
sfvo::model::SfvoNetwork perturbed_network(sfvo::PnpMode mode,
                                           sfvo::PnpImplementation implementation = sfvo::PnpImplementation::kAuto) {
  torch::manual_seed(21);
  sfvo::PnpOptions solver;
  solver.mode = mode;
  solver.implementation = implementation;
  solver.iterations = 8;
  // Two transformer layers, so that the second one's shifted windows and their mask are traced
  // (with one, a trace that lost the mask's labels went unnoticed: the exports of every trained
  // model ran their shifted windows unmasked).
  sfvo::model::SfvoNetwork net(sfvo::test::tiny_network_options(kUniMatchLayers), solver);
  torch::NoGradGuard no_grad;
  for (auto& p : net->parameters()) p.add_(0.01 * torch::randn_like(p));
  return net;
}

struct Case {
  sfvo::model::SfvoInputs inputs;
  std::vector<torch::IValue> stack;
};

// A scene other than the tracing example, with a warm start away from the identity.
Case scene_case(int64_t seed) {
  auto scene = sfvo::test::plane_scene(kH, kW, 7.0, 0.4, seed);
  Case c;
  c.inputs = scene.inputs;
  c.inputs.R_init = torch::eye(3).unsqueeze(0);
  c.inputs.t_init = torch::tensor({0.0f, 0.0f, -0.3f}).view({1, 3});
  c.stack = {c.inputs.left_t, c.inputs.right_t, c.inputs.left_t1, c.inputs.right_t1, c.inputs.intrinsics,
             c.inputs.baseline_m, c.inputs.R_init, c.inputs.t_init};
  return c;
}

std::string export_to_file(sfvo::model::SfvoNetwork& net, const std::string& name, bool half_weights = false,
                           sfvo::deploy::ExportPrecision precision = sfvo::deploy::ExportPrecision::kFloat32,
                           bool norm_kernels = false) {
  sfvo::deploy::ExportOptions options;
  options.height = kH;
  options.width = kW;
  options.half_weights = half_weights;
  options.precision = precision;
  options.norm_kernels = norm_kernels;
  options.config_json = "{\"note\": \"test\"}";
  auto module = sfvo::deploy::export_network(net, options);
  const std::string path = sfvo::test::make_temp_dir("sfvo_export") + "/" + name;
  sfvo::deploy::save_module(module, path);
  return path;
}

// The largest tensor baked into a method's graph, in elements (sub-blocks included).
int64_t largest_tensor_constant(const torch::jit::Block* block) {
  int64_t largest = 0;
  for (const auto* node : block->nodes()) {
    if (node->kind() == c10::prim::Constant && node->output()->type()->kind() == c10::TypeKind::TensorType) {
      largest = std::max(largest, torch::jit::toIValue(node->output())->toTensor().numel());
    }
    for (const auto* sub : node->blocks()) largest = std::max(largest, largest_tensor_constant(sub));
  }
  return largest;
}

}  // namespace

TEST_CASE("an export keeps no size-dependent tensor larger than one value per 1/8 pixel", "[deploy][export]") {
  // The shifted-window mask ([splits^2, Lw, Lw]) and the position encodings ([C, h, w]) are
  // computed in the graph: as constants they were most of a 480x640 export's 66 MB.
  auto net = perturbed_network(sfvo::PnpMode::kDecoupled);
  auto loaded = torch::jit::load(export_to_file(net, "constants.pt"));
  const int64_t eighth_pixels = (kH / 8) * (kW / 8);
  for (const std::string method : {"forward", "stereo", "pair"}) {
    CAPTURE(method);
    CHECK(largest_tensor_constant(loaded.get_method(method).graph()->block()) <= eighth_pixels);
  }
}

TEST_CASE("an exported model gives the C++ network's poses and maps on new inputs", "[deploy][export]") {
  for (const auto mode : {sfvo::PnpMode::kDecoupled, sfvo::PnpMode::kCoupled}) {
    CAPTURE(sfvo::to_string(mode));
    auto net = perturbed_network(mode);
    const std::string path = export_to_file(net, "model.pt");
    auto loaded = torch::jit::load(path);
    CHECK(loaded.attr("sfvo_format_version").toInt() == sfvo::deploy::kExportFormatVersion);
    CHECK(loaded.attr("input_height").toInt() == kH);
    CHECK(loaded.attr("input_width").toInt() == kW);
    CHECK(loaded.attr("solver_mode").toStringRef() == sfvo::to_string(mode));
    CHECK(loaded.attr("sfvo_config").toStringRef() == "{\"note\": \"test\"}");
    // Parameters are attributes of the module, not constants of the graph.
    CHECK(loaded.named_parameters().size() == net->named_parameters().size());
    for (int64_t seed : {31, 32}) {
      const auto c = scene_case(seed);
      torch::NoGradGuard no_grad;
      const auto expected = net->forward(c.inputs);
      const auto got = loaded.forward(c.stack).toTupleRef().elements();
      REQUIRE(got.size() == 12);
      CHECK(relative_error(got[0].toTensor(), expected.pose.R_next_cur) <= 1e-5);
      CHECK(relative_error(got[1].toTensor(), expected.pose.t_next_cur) <= 1e-5);
      CHECK(got[2].toTensor().equal(expected.pose.valid));
      CHECK(relative_error(got[3].toTensor(), expected.disparity_t) <= 1e-5);
      CHECK(relative_error(got[5].toTensor(), expected.flow_forward) <= 1e-5);
      CHECK(relative_error(got[10].toTensor(), expected.confidence.rotation_backward) <= 1e-5);
      if (mode == sfvo::PnpMode::kDecoupled) {
        CHECK(relative_error(got[9].toTensor(), expected.confidence.translation_forward) <= 1e-5);
      }
    }
  }
}

TEST_CASE("a network set to the fused solve exports the traceable tensor path", "[deploy][export][fused]") {
  // The fused solve writes through raw pointers, which a trace cannot record: export must take the
  // tensor path, or the model would return the example's uninitialised output buffers.
  auto net = perturbed_network(sfvo::PnpMode::kDecoupled, sfvo::PnpImplementation::kFused);
  auto loaded = torch::jit::load(export_to_file(net, "fused.pt"));
  const auto c = scene_case(33);
  torch::NoGradGuard no_grad;
  const auto expected = net->forward(c.inputs);  // the fused host solve
  const auto got = loaded.forward(c.stack).toTupleRef().elements();
  CHECK(got[2].toTensor().equal(expected.pose.valid));
  // Two float32 solves of the same system in different orders of arithmetic: the translation was
  // 1.2e-4 apart on a 2-core AMD EPYC (OpenBLAS), under 1e-4 on earlier machines.
  CHECK(relative_error(got[0].toTensor(), expected.pose.R_next_cur) <= 1e-4);
  CHECK(relative_error(got[1].toTensor(), expected.pose.t_next_cur) <= 3e-4);
}

TEST_CASE("Python's torch.jit.load runs an exported model to the same poses", "[deploy][export][python]") {
#ifndef SFVO_PYTHON_TORCH
  sfvo::test::skip_without_dependency("no python3 with torch at configure time (apt-get install python3-torch)");
#else
  auto net = perturbed_network(sfvo::PnpMode::kDecoupled);
  const std::string path = export_to_file(net, "model.pt");
  const auto c = scene_case(33);
  const std::string dir = sfvo::test::make_temp_dir("sfvo_export_py");
  const char* names[] = {"left_t", "right_t", "left_t1", "right_t1", "intrinsics", "baseline_m", "R_init", "t_init"};
  for (size_t i = 0; i < 8; ++i) sfvo::write_npy(dir + "/" + names[i] + ".npy", c.stack[i].toTensor());
  const std::string command = std::string(SFVO_PYTHON_TORCH) + " " + SFVO_RUN_EXPORTED_PY + " " + path + " " + dir;
  REQUIRE(std::system(command.c_str()) == 0);
  torch::NoGradGuard no_grad;
  const auto expected = net->forward(c.inputs);
  // 1e-4 for the pose: with OMP_NUM_THREADS=2 the two processes' BLAS round differently (1.3e-5 in t
  // measured), and 8 solver iterations carry that into the pose; the maps stay within 1e-5.
  CHECK(relative_error(sfvo::read_npy(dir + "/py_R.npy"), expected.pose.R_next_cur) <= 1e-4);
  CHECK(relative_error(sfvo::read_npy(dir + "/py_t.npy"), expected.pose.t_next_cur) <= 1e-4);
  CHECK(relative_error(sfvo::read_npy(dir + "/py_rotation_forward.npy"), expected.confidence.rotation_forward) <= 1e-5);
#endif
}

TEST_CASE("export rejects sizes the network cannot take and checkpoints that are not SFVO's", "[deploy][export]") {
  auto net = perturbed_network(sfvo::PnpMode::kDecoupled);
  sfvo::deploy::ExportOptions options;
  options.height = 60;
  options.width = kW;
  CHECK_THROWS_WITH(sfvo::deploy::export_network(net, options), Catch::Contains("height = 60"));
  const std::string dir = sfvo::test::make_temp_dir("sfvo_export_bad");
  std::ofstream(dir + "/ckpt.pt") << "not a checkpoint";
  CHECK_THROWS_AS(sfvo::deploy::network_from_checkpoint(dir + "/ckpt.pt"), sfvo::InputError);
  CHECK_THROWS_WITH(sfvo::deploy::network_from_checkpoint(dir + "/ckpt.pt"), Catch::Contains("ckpt.pt"));
}

TEST_CASE("the inference loader reads an export's attributes and refuses another device", "[deploy][export]") {
  auto net = perturbed_network(sfvo::PnpMode::kCoupled);
  const std::string path = export_to_file(net, "coupled.pt");
  const auto model = sfvo::pipeline::load_sfvo_model(path, torch::kCPU);
  CHECK(model.input_height == kH);
  CHECK(model.input_width == kW);
  CHECK(model.solver_mode == sfvo::PnpMode::kCoupled);
  CHECK(model.solver_iterations == 8);
  CHECK(model.device == "cpu");
  CHECK(model.attention_dtype == "float32");  // a CPU trace holds the float32 reference attention
  CHECK_THROWS_WITH(sfvo::pipeline::load_sfvo_model(path, torch::Device(torch::kCUDA, 0)),
                    Catch::Contains(path) && Catch::Contains("exported for cpu"));
  {
    auto altered = torch::jit::load(path);
    altered._ivalue()->setAttr("attention_dtype", std::string("bfloat16"));
    const std::string bad = sfvo::test::make_temp_dir("sfvo_export_bad") + "/bfloat16_attention.pt";
    altered.save(bad);
    CHECK_THROWS_WITH(sfvo::pipeline::load_sfvo_model(bad, torch::kCPU),
                      Catch::Contains(bad) && Catch::Contains("attention_dtype float32 or float16") &&
                          Catch::Contains("bfloat16"));
  }
  // The odometry's network (stereo per frame, then the pair) returns the model's own pose and no
  // translation maps.
  auto network = sfvo::pipeline::torchscript_network(model);
  const auto c = scene_case(34);
  sfvo::pipeline::NetworkInputs in{c.inputs.left_t, c.inputs.right_t, c.inputs.left_t1, c.inputs.right_t1,
                                   c.inputs.intrinsics, c.inputs.baseline_m, c.inputs.R_init, c.inputs.t_init};
  const auto fields = network->pair(in, network->stereo(in.left_t, in.right_t), network->stereo(in.left_t1, in.right_t1));
  CHECK(fields.R_next_cur.sizes() == torch::IntArrayRef({1, 3, 3}));
  CHECK_FALSE(fields.translation_forward.defined());
  torch::NoGradGuard no_grad;
  CHECK(relative_error(fields.t_next_cur, net->forward(c.inputs).pose.t_next_cur) <= 1e-5);
}

TEST_CASE("a TorchScript archive with damaged code is refused with the file's name", "[deploy][export]") {
  torch::jit::Module module("Damaged");
  module.define("def forward(self, x):\n    return x + 1\n");
  const std::string dir = sfvo::test::make_temp_dir("sfvo_export_damaged");
  module.save(dir + "/saved.pt");
  std::string bytes;
  {
    std::ifstream in(dir + "/saved.pt", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  // The archive stores its code uncompressed: one changed character, the length kept.
  const std::string code = "torch.add(x, 1)", damaged = "torch.add(x, $)";
  const size_t at = bytes.find(code);
  REQUIRE(at != std::string::npos);
  const size_t start = bytes.rfind("class Damaged", at);
  const size_t stop = bytes.find('\n', at);
  REQUIRE(start != std::string::npos);
  REQUIRE(stop != std::string::npos);
  const std::string before = bytes.substr(start, stop + 1 - start);
  bytes.replace(at, code.size(), damaged);
  const std::string after = bytes.substr(start, stop + 1 - start);
  auto write = [&](const std::string& name, const std::string& content) {
    std::ofstream(dir + "/" + name, std::ios::binary | std::ios::trunc) << content;
    return dir + "/" + name;
  };
  // As a damaged disk leaves it: the entry's CRC-32 no longer matches.
  const auto changed = write("changed.pt", bytes);
  CHECK_THROWS_AS(sfvo::pipeline::check_sfvo_model(changed), sfvo::InputError);
  CHECK_THROWS_WITH(sfvo::pipeline::check_sfvo_model(changed),
                    Catch::Contains(changed) && Catch::Contains("code/__torch__.py: expected CRC-32"));
  // With the CRC-32 rewritten too (a tool that edited the file), TorchScript's parser refuses it; its
  // error is not a c10::Error, and is still reported as the file's.
  REQUIRE(before.size() == after.size());
  auto little_endian = [](uint32_t v) {
    std::string s(4, '\0');
    for (int i = 0; i < 4; ++i) s[i] = static_cast<char>((v >> (8 * i)) & 0xFF);
    return s;
  };
  const std::string old_crc = little_endian(sfvo::zip_crc32(before)), new_crc = little_endian(sfvo::zip_crc32(after));
  size_t replaced = 0;
  for (auto p = bytes.find(old_crc); p != std::string::npos; p = bytes.find(old_crc, p + 4), ++replaced) {
    bytes.replace(p, 4, new_crc);
  }
  REQUIRE(replaced == 2);  // the local header and the central directory
  const auto edited = write("edited.pt", bytes);
  CHECK_THROWS_AS(sfvo::pipeline::check_sfvo_model(edited), sfvo::InputError);
  CHECK_THROWS_WITH(sfvo::pipeline::check_sfvo_model(edited),
                    Catch::Contains(edited) && Catch::Contains("TorchScript cannot read"));
}

TEST_CASE("the inference loader refuses an export with NaN weights and names the weight", "[deploy][export]") {
  auto net = perturbed_network(sfvo::PnpMode::kDecoupled);
  auto altered = torch::jit::load(export_to_file(net, "finite.pt"));
  const auto first = *altered.named_parameters(/*recurse=*/false).begin();
  auto damaged = first.value.clone();
  damaged.view(-1)[1] = std::numeric_limits<float>::quiet_NaN();
  altered._ivalue()->setAttr(first.name, damaged);
  const std::string bad = sfvo::test::make_temp_dir("sfvo_export_nan") + "/nan_weight.pt";
  altered.save(bad);
  CHECK_THROWS_AS(sfvo::pipeline::load_sfvo_model(bad, torch::kCPU), sfvo::InputError);
  CHECK_THROWS_WITH(sfvo::pipeline::load_sfvo_model(bad, torch::kCPU),
                    Catch::Contains(bad) && Catch::Contains(first.name + ": expected finite values, got 1 of " +
                                                                   std::to_string(first.value.numel()) + " NaN or inf"));
}

TEST_CASE("the runtime solves pair_problem with the traced solver's options to the traced pair's pose",
          "[deploy][export]") {
  auto net = perturbed_network(sfvo::PnpMode::kDecoupled);
  const std::string path = export_to_file(net, "decoupled.pt");
  const auto model = sfvo::pipeline::load_sfvo_model(path, torch::kCPU);
  REQUIRE(model.solver.has_value());
  const auto& traced = net->solver()->options();
  CHECK(model.solver->mode == sfvo::PnpMode::kDecoupled);
  CHECK(model.solver->iterations == 8);
  CHECK(model.solver->min_correspondences == traced.min_correspondences);
  CHECK(model.solver->relative_damping == traced.relative_damping);
  CHECK(model.solver->condition_tolerance == traced.condition_tolerance);
  CHECK(model.solver->wahba == traced.wahba);
  auto network = sfvo::pipeline::torchscript_network(model);
  auto module = model.module;
  for (int64_t seed : {36, 37}) {
    const auto c = scene_case(seed);
    sfvo::pipeline::NetworkInputs in{c.inputs.left_t, c.inputs.right_t, c.inputs.left_t1, c.inputs.right_t1,
                                     c.inputs.intrinsics, c.inputs.baseline_m, c.inputs.R_init, c.inputs.t_init};
    torch::NoGradGuard no_grad;
    const auto stereo_t = network->stereo(in.left_t, in.right_t), stereo_t1 = network->stereo(in.left_t1, in.right_t1);
    const auto fields = network->pair(in, stereo_t, stereo_t1);
    const auto pair = module.get_method("pair")({in.left_t, in.left_t1, stereo_t.disparity, stereo_t.features,
                                                 stereo_t1.disparity, stereo_t1.features, in.intrinsics, in.baseline_m,
                                                 in.R_init, in.t_init})
                          .toTupleRef()
                          .elements();
    // The pose moves away from the warm start, so equal poses are the solve's, not the input's.
    REQUIRE(relative_error(pair[1].toTensor(), c.inputs.t_init) > 1e-2);
    // The runtime takes `frame`'s flow features (frame_pair_problem): the flow backbone ran on one
    // image, not on a batch of two, and sums in another order: 1e-6 on the flow, up to 3e-5 on this
    // random network's translation.
    CHECK(relative_error(fields.R_next_cur, pair[0].toTensor()) <= 1e-5);
    CHECK(relative_error(fields.t_next_cur, pair[1].toTensor()) <= 1e-4);
    CHECK(fields.pose_valid.equal(pair[2].toTensor()));
    CHECK(relative_error(fields.flow_backward, pair[6].toTensor()) <= 1e-5);
    REQUIRE(fields.translation_forward.defined());
    CHECK(relative_error(fields.translation_backward, pair[11].toTensor()) <= 1e-5);
  }
}

TEST_CASE("on CUDA the exported model solved by the fused kernel gives the network's pose", "[deploy][export][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  const torch::Device cuda(torch::kCUDA);
  auto net = perturbed_network(sfvo::PnpMode::kDecoupled);
  net->to(cuda);
  const auto model = sfvo::pipeline::load_sfvo_model(export_to_file(net, "cuda.pt"), cuda);
  REQUIRE(model.solver.has_value());
  auto network = sfvo::pipeline::torchscript_network(model);
  auto module = model.module;
  const auto c = scene_case(38);
  auto on_cuda = [&](const torch::Tensor& t) { return t.to(cuda); };
  sfvo::pipeline::NetworkInputs in{on_cuda(c.inputs.left_t), on_cuda(c.inputs.right_t), on_cuda(c.inputs.left_t1),
                                   on_cuda(c.inputs.right_t1), on_cuda(c.inputs.intrinsics), on_cuda(c.inputs.baseline_m),
                                   on_cuda(c.inputs.R_init), on_cuda(c.inputs.t_init)};
  torch::NoGradGuard no_grad;
  const auto stereo_t = network->stereo(in.left_t, in.right_t), stereo_t1 = network->stereo(in.left_t1, in.right_t1);
  const auto fields = network->pair(in, stereo_t, stereo_t1);  // the fused kernel (auto on CUDA)
  // Without the kept flow features the runtime takes pair_problem, whose flow is the traced pair's:
  // the fused solve against the traced one on the same correspondences.
  const auto same_flow = network->pair(in, {stereo_t.disparity, stereo_t.features, torch::Tensor()},
                                       {stereo_t1.disparity, stereo_t1.features, torch::Tensor()});
  const auto traced = module.get_method("pair")({in.left_t, in.left_t1, stereo_t.disparity, stereo_t.features,
                                                 stereo_t1.disparity, stereo_t1.features, in.intrinsics, in.baseline_m,
                                                 in.R_init, in.t_init})
                          .toTupleRef()
                          .elements();  // the tensor path, traced
  sfvo::model::SfvoInputs inputs = c.inputs;
  for (auto* t : {&inputs.left_t, &inputs.right_t, &inputs.left_t1, &inputs.right_t1, &inputs.intrinsics,
                  &inputs.baseline_m, &inputs.R_init, &inputs.t_init})
    *t = on_cuda(*t);
  const auto expected = net->forward(inputs);
  CHECK(fields.pose_valid.equal(expected.pose.valid));
  // Export against the eager network: the fields first, so that a gap in the pose says where it
  // comes from (the session-15 export fault moved the stereo by 10-30 %).
  const double disparity = relative_error(fields.disparity_t1, expected.disparity_t1);
  const double flow = relative_error(fields.flow_forward, expected.flow_forward);
  const double weights = relative_error(fields.translation_forward, expected.confidence.translation_forward);
  WARN("export - network on CUDA, relative: disparity " << disparity << ", flow " << flow << ", translation weights "
                                                        << weights);
  CHECK(disparity <= 1e-3);
  // The runtime's flow comes from frame_pair_problem: the flow backbone ran on one image per call
  // (`frame`), the eager network's on both images at once, and under TF32 cuDNN rounds the two
  // batch sizes differently: 4.2e-3 on an H200 (session 25), against 8.2e-4 with both on two.
  CHECK(flow <= 1e-2);
  CHECK(weights <= 1e-3);
  // The eager network's instance norms are the fused CUDA kernel, the trace's LibTorch's (a trace
  // records tensor operations only); under cuDNN's TF32 convolutions their rounding grows. On an
  // H200 (session 24): disparity 3.6e-4, flow 8.2e-4, weights 2.5e-4, rotation 1.9e-4. The
  // rotation is held to the fields' bound.
  CHECK(relative_error(fields.R_next_cur, expected.pose.R_next_cur) <= 1e-3);
  // The first run on an H100 (session 23) gave 2.6e-3 here, with the fused kernel within 1e-4 of
  // the traced solve (below): the eager and traced graphs run different CUDA kernels, and this
  // random network's translation solve magnifies their rounding.
  CHECK(relative_error(fields.t_next_cur, expected.pose.t_next_cur) <= 1e-2);
  CHECK(relative_error(same_flow.t_next_cur, traced[1].toTensor()) <= 1e-4);
  CHECK(relative_error(same_flow.R_next_cur, traced[0].toTensor()) <= 1e-4);
}

TEST_CASE("an export with fp16 weights is half the size and computes what the rounded weights give",
          "[deploy][export]") {
  auto net = perturbed_network(sfvo::PnpMode::kDecoupled);
  const std::string full = export_to_file(net, "fp32.pt");
  const std::string half = export_to_file(net, "fp16.pt", /*half_weights=*/true);
  const auto file_size = [](const std::string& path) {
    return static_cast<double>(std::ifstream(path, std::ios::binary | std::ios::ate).tellg());
  };
  CHECK(file_size(half) < 0.56 * file_size(full));
  auto loaded = torch::jit::load(half);
  CHECK(loaded.attr("weights_dtype").toStringRef() == "float16");
  for (const auto& p : loaded.named_parameters()) CHECK(p.value.scalar_type() == torch::kHalf);
  // The reference: the C++ network with every weight rounded to fp16.
  {
    torch::NoGradGuard no_grad;
    for (auto& p : net->parameters()) p.copy_(p.to(torch::kHalf).to(torch::kFloat));
  }
  const auto c = scene_case(35);
  torch::NoGradGuard no_grad;
  const auto expected = net->forward(c.inputs);
  const auto got = loaded.forward(c.stack).toTupleRef().elements();
  CHECK(relative_error(got[1].toTensor(), expected.pose.t_next_cur) <= 1e-5);
  CHECK(relative_error(got[5].toTensor(), expected.flow_forward) <= 1e-5);
  CHECK(relative_error(got[9].toTensor(), expected.confidence.translation_forward) <= 1e-5);
  // The inference loader turns the weights back into fp32 once; the pose is unchanged.
  const auto model = sfvo::pipeline::load_sfvo_model(half, torch::kCPU);
  for (const auto& p : model.module.named_parameters()) CHECK(p.value.scalar_type() == torch::kFloat);
  auto module = model.module;
  const auto reloaded = module.forward(c.stack).toTupleRef().elements();
  CHECK(relative_error(reloaded[1].toTensor(), expected.pose.t_next_cur) <= 1e-5);
#ifdef SFVO_PYTHON_TORCH
  // Python loads the fp16 file as it is.
  const std::string dir = sfvo::test::make_temp_dir("sfvo_export_py16");
  const char* names[] = {"left_t", "right_t", "left_t1", "right_t1", "intrinsics", "baseline_m", "R_init", "t_init"};
  for (size_t i = 0; i < 8; ++i) sfvo::write_npy(dir + "/" + names[i] + ".npy", c.stack[i].toTensor());
  const std::string command = std::string(SFVO_PYTHON_TORCH) + " " + SFVO_RUN_EXPORTED_PY + " " + half + " " + dir;
  REQUIRE(std::system(command.c_str()) == 0);
  CHECK(relative_error(sfvo::read_npy(dir + "/py_t.npy"), expected.pose.t_next_cur) <= 1e-4);  // as above
#endif
}

TEST_CASE("training can start from an exported model's weights, fp16 ones widened", "[deploy][export][training]") {
  auto net = perturbed_network(sfvo::PnpMode::kDecoupled);
  const std::string path = export_to_file(net, "init.pt", /*half_weights=*/true);
  std::map<std::string, torch::Tensor> exported;
  for (const auto& p : net->named_parameters()) exported[p.key()] = p.value().to(torch::kHalf).to(torch::kFloat);

  torch::manual_seed(99);  // other initial weights
  sfvo::model::SfvoNetwork fresh(sfvo::test::tiny_network_options(kUniMatchLayers), sfvo::PnpOptions{});
  sfvo::training::load_checkpoint_weights(path, *fresh);
  double largest = 0.0;
  for (const auto& p : fresh->named_parameters()) largest = std::max(largest, sfvo::test::max_abs_diff(p.value(), exported.at(p.key())));
  CHECK(largest == 0.0);  // the rounded weights exactly: nothing else moved them

  // With prefixes only the UniMatch models come over; the head keeps its own initialisation.
  torch::manual_seed(99);
  sfvo::model::SfvoNetwork partial(sfvo::test::tiny_network_options(kUniMatchLayers), sfvo::PnpOptions{});
  std::map<std::string, torch::Tensor> before;
  for (const auto& p : partial->named_parameters()) before[p.key()] = p.value().clone();
  sfvo::training::load_checkpoint_weights(path, *partial, {"stereo.", "flow."});
  for (const auto& p : partial->named_parameters()) {
    CAPTURE(p.key());
    const bool unimatch = p.key().rfind("stereo.", 0) == 0 || p.key().rfind("flow.", 0) == 0;
    CHECK(sfvo::test::max_abs_diff(p.value(), unimatch ? exported.at(p.key()) : before.at(p.key())) == 0.0);
  }

  // An export of another architecture is refused by name and shape, before anything is copied.
  auto options = sfvo::test::tiny_network_options(kUniMatchLayers);
  options.confidence.d_model *= 2;
  sfvo::model::SfvoNetwork wider(options, sfvo::PnpOptions{});
  CHECK_THROWS_WITH(sfvo::training::load_checkpoint_weights(path, *wider),
                    Catch::Contains(path) && Catch::Contains("model/confidence.") && Catch::Contains("expected"));
  // A file that is neither a checkpoint nor an export still says what it expected.
  const std::string junk = sfvo::test::make_temp_dir("sfvo_export") + "/junk.pt";
  std::ofstream(junk) << "not a model";
  CHECK_THROWS_WITH(sfvo::training::load_checkpoint_weights(junk, *fresh), Catch::Contains(junk));
}

TEST_CASE("on CUDA a trace made with TF32 allowed holds float16 attention, which strict float32 refuses",
          "[deploy][export][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  const torch::Device cuda(torch::kCUDA);
  auto net = perturbed_network(sfvo::PnpMode::kDecoupled);
  net->to(cuda);
  at::globalContext().setAllowTF32CuBLAS(true);
  const std::string fast = export_to_file(net, "cuda_tf32.pt");
  at::globalContext().setAllowTF32CuBLAS(false);
  const std::string strict = export_to_file(net, "cuda_strict.pt");
  CHECK(sfvo::pipeline::load_sfvo_model(strict, cuda).attention_dtype == "float32");
  CHECK_THROWS_WITH(sfvo::pipeline::load_sfvo_model(fast, cuda), Catch::Contains(fast) && Catch::Contains("--no-tf32"));
  at::globalContext().setAllowTF32CuBLAS(true);
  CHECK(sfvo::pipeline::load_sfvo_model(fast, cuda).attention_dtype == "float16");
  at::globalContext().setAllowTF32CuBLAS(false);
}

TEST_CASE("frame computes each frame's flow features once, and frame_pair_problem gives pair_problem's result",
          "[deploy][export]") {
  auto net = perturbed_network(sfvo::PnpMode::kDecoupled);
  const auto model = sfvo::pipeline::load_sfvo_model(export_to_file(net, "frames.pt"), torch::kCPU);
  auto module = model.module;
  const auto c = scene_case(39);
  torch::NoGradGuard no_grad;
  const auto frame = module.get_method("frame")({c.inputs.left_t, c.inputs.right_t}).toTupleRef().elements();
  const auto stereo = module.get_method("stereo")({c.inputs.left_t, c.inputs.right_t}).toTupleRef().elements();
  REQUIRE(frame.size() == 3);
  CHECK(relative_error(frame[0].toTensor(), stereo[0].toTensor()) <= 1e-6);
  CHECK(relative_error(frame[2].toTensor(), net->flow_features(c.inputs.left_t)) <= 1e-6);
  const auto frame1 = module.get_method("frame")({c.inputs.left_t1, c.inputs.right_t1}).toTupleRef().elements();
  const auto given = module.get_method("frame_pair_problem")({c.inputs.left_t, c.inputs.left_t1, frame[0], frame[1],
                                                             frame[2], frame1[0], frame1[1], frame1[2],
                                                             c.inputs.intrinsics, c.inputs.baseline_m})
                         .toTupleRef()
                         .elements();
  const auto computed = module.get_method("pair_problem")({c.inputs.left_t, c.inputs.left_t1, frame[0], frame[1],
                                                          frame1[0], frame1[1], c.inputs.intrinsics,
                                                          c.inputs.baseline_m})
                            .toTupleRef()
                            .elements();
  REQUIRE(given.size() == computed.size());
  // The backbone on one image instead of a batch of two sums in another order (1.4e-6 on the flow).
  for (size_t i = 0; i < given.size(); ++i) {
    INFO("pair_problem field " << i);
    const auto a = given[i].toTensor(), b = computed[i].toTensor();
    if (a.is_floating_point()) {
      CHECK(relative_error(a, b) <= 1e-5);
    } else {
      CHECK(a.equal(b));
    }
  }
  // Other images' features change the answer: the method reads them instead of the images.
  const auto other = module.get_method("frame_pair_problem")({c.inputs.left_t, c.inputs.left_t1, frame[0], frame[1],
                                                             frame1[2], frame1[0], frame1[1], frame[2],
                                                             c.inputs.intrinsics, c.inputs.baseline_m})
                         .toTupleRef()
                         .elements();
  CHECK(relative_error(other[2].toTensor(), computed[2].toTensor()) > 1e-2);  // the forward flow
  // The odometry's network carries the features from `frame` to frame_pair_problem.
  auto network = sfvo::pipeline::torchscript_network(model);
  CHECK(network->stereo(c.inputs.left_t, c.inputs.right_t).flow_features.defined());
}

TEST_CASE("mixed-precision export names its precision and is refused off CUDA", "[deploy][export]") {
  using sfvo::deploy::ExportPrecision;
  CHECK(sfvo::deploy::export_precision_from_string("bf16") == ExportPrecision::kBFloat16);
  CHECK(sfvo::deploy::export_precision_from_string("fp16") == ExportPrecision::kFloat16);
  CHECK(sfvo::deploy::to_string(sfvo::deploy::export_precision_from_string("fp32")) == "float32");
  CHECK_THROWS_WITH(sfvo::deploy::export_precision_from_string("int8"), Catch::Contains("'int8'"));
  auto net = perturbed_network(sfvo::PnpMode::kDecoupled);
  CHECK_THROWS_WITH(export_to_file(net, "bf16.pt", false, ExportPrecision::kBFloat16),
                    Catch::Contains("bfloat16") && Catch::Contains("CUDA"));
  const auto model = sfvo::pipeline::load_sfvo_model(export_to_file(net, "fp32.pt"), torch::kCPU);
  CHECK(model.precision == "float32");
  auto altered = model.module.clone();
  altered._ivalue()->setAttr("precision", std::string("int8"));
  const std::string bad = sfvo::test::make_temp_dir("sfvo_export_bad") + "/int8.pt";
  altered.save(bad);
  CHECK_THROWS_WITH(sfvo::pipeline::load_sfvo_model(bad, torch::kCPU),
                    Catch::Contains(bad) && Catch::Contains("precision float32, bfloat16 or float16"));
}

TEST_CASE("on CUDA a bf16 export computes in bf16 and returns float32 fields near the fp32 export's",
          "[deploy][export][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  const torch::Device cuda(torch::kCUDA);
  auto net = perturbed_network(sfvo::PnpMode::kDecoupled);
  net->to(cuda);
  const auto mixed =
      sfvo::pipeline::load_sfvo_model(export_to_file(net, "cuda_bf16.pt", false, sfvo::deploy::ExportPrecision::kBFloat16), cuda);
  const auto plain = sfvo::pipeline::load_sfvo_model(export_to_file(net, "cuda_fp32.pt"), cuda);
  CHECK(mixed.precision == "bfloat16");
  const auto c = scene_case(40);
  auto on_cuda = [&](const torch::Tensor& t) { return t.to(cuda); };
  sfvo::pipeline::NetworkInputs in{on_cuda(c.inputs.left_t), on_cuda(c.inputs.right_t), on_cuda(c.inputs.left_t1),
                                   on_cuda(c.inputs.right_t1), on_cuda(c.inputs.intrinsics), on_cuda(c.inputs.baseline_m),
                                   on_cuda(c.inputs.R_init), on_cuda(c.inputs.t_init)};
  torch::NoGradGuard no_grad;
  auto run = [&](const sfvo::pipeline::SfvoModelFile& model) {
    auto network = sfvo::pipeline::torchscript_network(model);
    const auto t = network->stereo(in.left_t, in.right_t), t1 = network->stereo(in.left_t1, in.right_t1);
    return std::make_pair(t, network->pair(in, t, t1));
  };
  const auto [mixed_state, mixed_fields] = run(mixed);
  const auto [plain_state, plain_fields] = run(plain);
  // Autocast traced in: the flow backbone's features (a convolution's output) are bf16 without
  // autocast at run time (the stereo transformer's end in a layer norm: float32 either way).
  CHECK(mixed_state.flow_features.scalar_type() == torch::kBFloat16);
  CHECK(plain_state.flow_features.scalar_type() == torch::kFloat32);
  for (const auto* t : {&mixed_fields.disparity_t, &mixed_fields.flow_forward, &mixed_fields.rotation_forward,
                        &mixed_fields.translation_backward, &mixed_fields.R_next_cur, &mixed_fields.t_next_cur}) {
    CHECK(t->scalar_type() == torch::kFloat32);
    CHECK(torch::isfinite(*t).all().item<bool>());
  }
  const double disparity = relative_error(mixed_fields.disparity_t, plain_fields.disparity_t);
  const double flow = relative_error(mixed_fields.flow_forward, plain_fields.flow_forward);
  const double rotation = relative_error(mixed_fields.R_next_cur, plain_fields.R_next_cur);
  WARN("bf16 export - fp32 export, relative: disparity " << disparity << ", flow " << flow << ", rotation " << rotation);
  // bf16 keeps 8 bits of mantissa: loose bounds for its rounding, tight enough to catch a field of
  // the wrong input or a cast lost on the way.
  CHECK(disparity > 0.0);
  CHECK(disparity <= 0.1);
  CHECK(flow <= 0.1);
  CHECK(rotation <= 0.02);
}

namespace {

int count_kind(const torch::jit::Module& module, const char* method, const char* kind) {
  int n = 0;
  for (const auto* node : module.get_method(method).graph()->nodes()) {
    n += node->kind().toQualString() == std::string(kind) ? 1 : 0;
  }
  return n;
}

}  // namespace

TEST_CASE("an export with the norm kernels calls the sfvo:: operators and computes the plain export's result",
          "[deploy][export]") {
  auto net = perturbed_network(sfvo::PnpMode::kDecoupled);
  const auto kernels = sfvo::pipeline::load_sfvo_model(
      export_to_file(net, "norm_kernels.pt", false, sfvo::deploy::ExportPrecision::kFloat32, /*norm_kernels=*/true),
      torch::kCPU);
  const auto plain = sfvo::pipeline::load_sfvo_model(export_to_file(net, "plain.pt"), torch::kCPU);
  CHECK(kernels.norm_kernels == "sfvo");
  CHECK(plain.norm_kernels == "libtorch");
  // Per frame: the stereo and the flow backbones' instance norms, and the stereo transformer's
  // layer norms; the pair: the flow transformer's and the confidence head's.
  CHECK(count_kind(kernels.module, "frame", "sfvo::instance_norm") > 0);
  CHECK(count_kind(kernels.module, "frame", "sfvo::layer_norm") > 0);
  CHECK(count_kind(kernels.module, "frame_pair_problem", "sfvo::layer_norm") > 0);
  CHECK(count_kind(kernels.module, "frame_pair_problem", "sfvo::instance_norm") == 0);  // no backbone runs
  CHECK(count_kind(plain.module, "frame", "sfvo::instance_norm") == 0);
  CHECK(count_kind(plain.module, "frame", "aten::instance_norm") + count_kind(plain.module, "frame", "aten::batch_norm") > 0);
  const auto c = scene_case(41);
  sfvo::pipeline::NetworkInputs in{c.inputs.left_t, c.inputs.right_t, c.inputs.left_t1, c.inputs.right_t1,
                                   c.inputs.intrinsics, c.inputs.baseline_m, c.inputs.R_init, c.inputs.t_init};
  torch::NoGradGuard no_grad;
  auto run = [&](const sfvo::pipeline::SfvoModelFile& model) {
    auto network = sfvo::pipeline::torchscript_network(model);
    return network->pair(in, network->stereo(in.left_t, in.right_t), network->stereo(in.left_t1, in.right_t1));
  };
  const auto a = run(kernels), b = run(plain);
  CHECK(relative_error(a.disparity_t1, b.disparity_t1) <= 1e-5);
  CHECK(relative_error(a.flow_backward, b.flow_backward) <= 1e-5);
  CHECK(relative_error(a.translation_forward, b.translation_forward) <= 1e-5);
  CHECK(relative_error(a.t_next_cur, b.t_next_cur) <= 1e-4);
}

TEST_CASE("on CUDA an export with the norm kernels gives the plain export's fields, in fp32 and in fp16",
          "[deploy][export][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  const torch::Device cuda(torch::kCUDA);
  auto net = perturbed_network(sfvo::PnpMode::kDecoupled);
  net->to(cuda);
  const auto c = scene_case(42);
  auto on_cuda = [&](const torch::Tensor& t) { return t.to(cuda); };
  sfvo::pipeline::NetworkInputs in{on_cuda(c.inputs.left_t), on_cuda(c.inputs.right_t), on_cuda(c.inputs.left_t1),
                                   on_cuda(c.inputs.right_t1), on_cuda(c.inputs.intrinsics), on_cuda(c.inputs.baseline_m),
                                   on_cuda(c.inputs.R_init), on_cuda(c.inputs.t_init)};
  torch::NoGradGuard no_grad;
  auto run = [&](const std::string& path) {
    auto network = sfvo::pipeline::torchscript_network(sfvo::pipeline::load_sfvo_model(path, cuda));
    return network->pair(in, network->stereo(in.left_t, in.right_t), network->stereo(in.left_t1, in.right_t1));
  };
  for (const auto precision : {sfvo::deploy::ExportPrecision::kFloat32, sfvo::deploy::ExportPrecision::kFloat16}) {
    const auto a = run(export_to_file(net, "kernels.pt", false, precision, /*norm_kernels=*/true));
    const auto b = run(export_to_file(net, "plain.pt", false, precision));
    const double disparity = relative_error(a.disparity_t1, b.disparity_t1);
    const double flow = relative_error(a.flow_forward, b.flow_forward);
    const double weights = relative_error(a.translation_forward, b.translation_forward);
    WARN(sfvo::deploy::to_string(precision) << " export, norm kernels - LibTorch's, relative: disparity " << disparity
                                            << ", flow " << flow << ", translation weights " << weights);
    // fp32: the kernels' rounding against cuDNN's (the eager network's bound, 1e-3); fp16: both
    // round to 11 bits, but at different places.
    const double bound = precision == sfvo::deploy::ExportPrecision::kFloat32 ? 1e-3 : 5e-2;
    CHECK(disparity <= bound);
    CHECK(flow <= bound);
    CHECK(weights <= bound);
  }
}
