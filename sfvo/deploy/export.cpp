#include "sfvo/deploy/export.h"

#include <torch/csrc/jit/frontend/tracer.h>
#include <torch/csrc/jit/ir/ir.h>

#include <algorithm>
#include <functional>
#include <optional>
#include <stdexcept>
#include <unordered_set>

#include "sfvo/config/experiment_config.h"
#include "sfvo/core/atomic_file.h"
#include "sfvo/core/error.h"
#include "sfvo/core/exported_names.h"
#include "sfvo/core/heap_reuse.h"
#include "sfvo/core/torch_compat.h"
#include "sfvo/core/zip_checksums.h"
#include "sfvo/model/unimatch/attention.h"
#include "sfvo/model/unimatch/norm_operators.h"
#include "sfvo/training/checkpoint.h"

namespace sfvo::deploy {

void ExportOptions::validate(int64_t divisor) const {
  std::string problems;
  auto rule = [&](bool ok, const std::string& what) {
    if (!ok) problems += (problems.empty() ? "" : "; ") + what;
  };
  rule(height > 0 && height % divisor == 0,
       "height = " + std::to_string(height) + " violates > 0 and a multiple of " + std::to_string(divisor));
  rule(width > 0 && width % divisor == 0,
       "width = " + std::to_string(width) + " violates > 0 and a multiple of " + std::to_string(divisor));
  if (!problems.empty()) throw std::invalid_argument("export: " + problems);
}

ExportPrecision export_precision_from_string(const std::string& text) {
  if (text == "fp32") return ExportPrecision::kFloat32;
  if (text == "bf16") return ExportPrecision::kBFloat16;
  if (text == "fp16") return ExportPrecision::kFloat16;
  throw std::invalid_argument("export precision: expected fp32, bf16 or fp16, got '" + text + "'");
}

std::string to_string(ExportPrecision precision) {
  switch (precision) {
    case ExportPrecision::kBFloat16:
      return "bfloat16";
    case ExportPrecision::kFloat16:
      return "float16";
    case ExportPrecision::kFloat32:
      break;
  }
  return "float32";
}

namespace {

// compute() under CUDA autocast to `dtype` (kFloat: without autocast).
template <class Compute>
auto under_autocast(at::ScalarType dtype, const Compute& compute) {
  std::optional<compat::CudaAutocastGuard> mixed;
  if (dtype != at::kFloat) mixed.emplace(dtype);
  return compute();
}

// Traces `fn` on `inputs` with the module as `self` (its attributes become the graph's parameter
// reads) and adds the graph as method `name`.
// Under `autocast` (kFloat: none) the trace records autocast's casts; one autocast scope per method,
// so that no cast cached in one method's trace is read by another's.
void add_traced_method(torch::jit::Module& module, const std::string& name, torch::jit::Stack inputs,
                       const std::vector<std::string>& argument_names,
                       const std::function<torch::jit::Stack(torch::jit::Stack)>& fn,
                       at::ScalarType autocast = at::kFloat) {
  auto traced = [&](torch::jit::Stack s) { return under_autocast(autocast, [&] { return fn(std::move(s)); }); };
  auto state = torch::jit::tracer::trace(
                   std::move(inputs), traced, [](const torch::autograd::Variable&) { return std::string(); },
                   /*strict=*/false, /*force_outplace=*/false, &module, argument_names)
                   .first;
  const auto qualified = c10::QualifiedName(*module.type()->name(), name);
  module.type()->addMethod(module._ivalue()->compilation_unit()->create_function(qualified, state->graph));
  // The graph's nodes were allocated among the pass's tensors and would keep their freed blocks
  // from being reused by the next method's pass (sfvo/core/heap_reuse.h).
  return_free_heap_memory();
}

// Replaces each fp32 tensor attribute by its fp16 rounding and puts a cast back to fp32 after every
// read of it in every method, so the graphs compute exactly what they did with the rounded weights.
void store_weights_as_half(torch::jit::Module& module) {
  std::unordered_set<std::string> halved;
  for (const auto& slot : module.named_attributes(/*recurse=*/false)) {
    if (!slot.value.isTensor() || slot.value.toTensor().scalar_type() != torch::kFloat) continue;
    module._ivalue()->setAttr(slot.name, slot.value.toTensor().detach().to(torch::kHalf));
    halved.insert(slot.name);
  }
  for (const auto& method : module.get_methods()) {
    const auto graph = method.graph();
    // Traced graphs are flat, but a read inside a block would otherwise be missed silently.
    std::vector<torch::jit::Node*> reads;
    std::function<void(torch::jit::Block*)> collect = [&](torch::jit::Block* block) {
      for (auto* node : block->nodes()) {
        if (node->kind() == c10::prim::GetAttr && halved.count(node->s(c10::attr::name))) reads.push_back(node);
        for (auto* inner : node->blocks()) collect(inner);
      }
    };
    collect(graph->block());
    for (auto* read : reads) {
      torch::jit::WithInsertPoint after_read(read->next());
      auto* as_float = graph->insert(
          c10::aten::to, {torch::jit::NamedValue(read->output()), torch::jit::NamedValue(c10::IValue(c10::ScalarType::Float))});
      read->output()->replaceAllUsesAfterNodeWith(as_float->node(), as_float);
    }
  }
}

}  // namespace

torch::jit::Module export_network(model::SfvoNetwork& network, const ExportOptions& options) {
  options.validate(network->options().size_divisor());
  network->eval();
  torch::NoGradGuard no_grad;
  std::optional<unimatch::NormOperatorsInTrace> norm_operators;
  if (options.norm_kernels) norm_operators.emplace();

  torch::jit::Module module("SfvoInference");
  // The module holds the network's own tensors, so the tracer finds each parameter as an attribute
  // of `self` instead of baking it into the graph as a constant.
  for (const auto& p : network->named_parameters()) module.register_parameter(exported_attribute_name(p.key()), p.value(), false);
  for (const auto& b : network->named_buffers()) module.register_buffer(exported_attribute_name(b.key()), b.value());
  const auto& solver = network->solver()->options();
  module.register_attribute("sfvo_format_version", c10::IntType::get(), kExportFormatVersion);
  module.register_attribute("input_height", c10::IntType::get(), options.height);
  module.register_attribute("input_width", c10::IntType::get(), options.width);
  module.register_attribute("size_divisor", c10::IntType::get(), network->options().size_divisor());
  module.register_attribute("solver_mode", c10::StringType::get(), to_string(solver.mode));
  module.register_attribute("solver_iterations", c10::IntType::get(), static_cast<int64_t>(solver.iterations));
  // The rest of the solver's options, so that a runtime can solve pair_problem's correspondences
  // itself exactly as the traced `pair` does (and with the fused CUDA kernel, which a trace cannot hold).
  module.register_attribute("solver_min_correspondences", c10::IntType::get(),
                            static_cast<int64_t>(solver.min_correspondences));
  module.register_attribute("solver_relative_damping", c10::FloatType::get(), solver.relative_damping);
  module.register_attribute("solver_rank_tolerance", c10::FloatType::get(), solver.rank_tolerance);
  module.register_attribute("solver_condition_tolerance", c10::FloatType::get(), solver.condition_tolerance);
  module.register_attribute("solver_wahba", c10::StringType::get(), to_string(solver.wahba));
  module.register_attribute("min_disparity", c10::FloatType::get(), network->options().min_disparity);
  module.register_attribute("sfvo_config", c10::StringType::get(), options.config_json);
  // A trace records the device of the tensors it creates (identity warm starts, pixel grids), so
  // the model runs where it was traced; sfvo_infer checks this attribute against --device.
  const auto device = network->parameters().front().device();
  module.register_attribute("device", c10::StringType::get(), std::string(device.is_cuda() ? "cuda" : "cpu"));
  // The trace keeps the attention precision of the moment it ran (a trace has no branches): float16
  // kernels for float32 attention where TF32 was allowed on CUDA (unimatch::attention_in_half_under_tf32).
  const auto probe = torch::zeros({1, 1, 8}, torch::TensorOptions().device(device));
  module.register_attribute("attention_dtype", c10::StringType::get(),
                            std::string(unimatch::attention_in_half_under_tf32(probe, probe, probe) ? "float16" : "float32"));

  // Example inputs of the exported size: a textured pair, so that every branch is exercised.
  const auto image_options = torch::TensorOptions().device(device);
  auto image = [&] { return torch::rand({1, 3, options.height, options.width}, image_options) * 255.0; };
  const double f = static_cast<double>(options.width);
  const auto left_t = image(), right_t = image(), left_t1 = image(), right_t1 = image();
  const auto intrinsics =
      torch::tensor({f, f, (options.width - 1) / 2.0, (options.height - 1) / 2.0}, image_options).view({1, 4});
  const auto baseline = torch::full({1}, 0.5, image_options);
  const auto R_init = torch::eye(3, image_options).unsqueeze(0), t_init = torch::zeros({1, 3}, image_options);
  const bool decoupled = solver.mode == PnpMode::kDecoupled;
  const bool mixed = options.precision != ExportPrecision::kFloat32;
  if (mixed && !device.is_cuda()) {
    throw std::invalid_argument("export: precision " + to_string(options.precision) +
                                " is CUDA autocast traced in: expected the network on CUDA, got it on " + device.str());
  }
  const at::ScalarType autocast = options.precision == ExportPrecision::kBFloat16 ? at::kBFloat16
                                  : options.precision == ExportPrecision::kFloat16 ? at::kHalf
                                                                                   : at::kFloat;
  auto trace = [&](const std::string& name, torch::jit::Stack inputs, const std::vector<std::string>& argument_names,
                   const std::function<torch::jit::Stack(torch::jit::Stack)>& fn) {
    add_traced_method(module, name, std::move(inputs), argument_names, fn, autocast);
  };
  // The example inputs of the methods that take another method's outputs, in the dtypes that
  // method returns.
  auto as_traced = [&](const auto& compute) { return under_autocast(autocast, compute); };
  // The methods' results that the runtime reads stay float32 whatever the precision (they are
  // already: the network casts its fields back; this makes it part of the format).
  auto tuple = [mixed](std::vector<c10::IValue> fields) {
    if (mixed) {
      for (auto& field : fields) {
        if (field.isTensor() && field.toTensor().is_floating_point()) field = field.toTensor().to(torch::kFloat);
      }
    }
    return torch::jit::Stack{c10::ivalue::Tuple::create(std::move(fields))};
  };
  auto pose_tuple = [decoupled, &tuple](const model::SfvoOutput& out) -> torch::jit::Stack {
    const auto& c = out.confidence;
    std::vector<c10::IValue> fields = {out.pose.R_next_cur, out.pose.t_next_cur,
                                       out.pose.valid,      out.disparity_t,
                                       out.disparity_t1,    out.flow_forward,
                                       out.flow_backward,   out.intrinsics,
                                       c.rotation_forward,  decoupled ? c.translation_forward : c.rotation_forward,
                                       c.rotation_backward, decoupled ? c.translation_backward : c.rotation_backward};
    return tuple(std::move(fields));
  };

  trace("forward", {left_t, right_t, left_t1, right_t1, intrinsics, baseline, R_init, t_init},
        {"left_t", "right_t", "left_t1", "right_t1", "intrinsics", "baseline_m", "R_init", "t_init"},
        [&](torch::jit::Stack s) {
          model::SfvoInputs in;
          in.left_t = s[0].toTensor();
          in.right_t = s[1].toTensor();
          in.left_t1 = s[2].toTensor();
          in.right_t1 = s[3].toTensor();
          in.intrinsics = s[4].toTensor();
          in.baseline_m = s[5].toTensor();
          in.R_init = s[6].toTensor();
          in.t_init = s[7].toTensor();
          return pose_tuple(network->forward(in));
        });
  trace("stereo", {left_t, right_t}, {"left", "right"}, [&](torch::jit::Stack s) {
    const auto match = network->match_stereo(s[0].toTensor(), s[1].toTensor());
    return torch::jit::Stack{c10::ivalue::Tuple::create({match.disparity, match.features})};
  });
  const auto stereo_t = as_traced([&] { return network->match_stereo(left_t, right_t); });
  const auto stereo_t1 = as_traced([&] { return network->match_stereo(left_t1, right_t1); });
  // pair and pair_problem take (left_t, left_t1, disparity_t, features_t, disparity_t1, features_t1,
  // intrinsics, baseline_m, ...).
  auto pair_inputs = [](const torch::jit::Stack& s) {
    model::SfvoInputs in;
    in.left_t = s[0].toTensor();
    in.left_t1 = s[1].toTensor();
    in.intrinsics = s[6].toTensor();
    in.baseline_m = s[7].toTensor();
    return in;
  };
  auto stereo_at = [](const torch::jit::Stack& s, size_t i) -> model::StereoMatch {
    return {s[i].toTensor(), s[i + 1].toTensor()};
  };
  trace("pair",
        {left_t, left_t1, stereo_t.disparity, stereo_t.features, stereo_t1.disparity, stereo_t1.features, intrinsics,
         baseline, R_init, t_init},
        {"left_t", "left_t1", "disparity_t", "features_t", "disparity_t1", "features_t1", "intrinsics", "baseline_m",
         "R_init", "t_init"},
        [&](torch::jit::Stack s) {
          auto in = pair_inputs(s);
          in.R_init = s[8].toTensor();
          in.t_init = s[9].toTensor();
          return pose_tuple(network->forward_with_stereo(in, stereo_at(s, 2), stereo_at(s, 4)));
        });
  // `pair` without its solve: the same fields and the bidirectional problem the solver would take
  // (points, bearings, masks; the weights are the confidence maps flattened).
  auto problem_tuple = [decoupled, &tuple](const model::SfvoOutput& out) {
    const auto& c = out.confidence;
    const auto& f = out.correspondences.forward;
    const auto& b = out.correspondences.backward;
    std::vector<c10::IValue> fields = {out.disparity_t,
                                       out.disparity_t1,
                                       out.flow_forward,
                                       out.flow_backward,
                                       out.intrinsics,
                                       c.rotation_forward,
                                       decoupled ? c.translation_forward : c.rotation_forward,
                                       c.rotation_backward,
                                       decoupled ? c.translation_backward : c.rotation_backward,
                                       f.points,
                                       f.bearings,
                                       f.valid,
                                       b.points,
                                       b.bearings,
                                       b.valid};
    return tuple(std::move(fields));
  };
  trace("pair_problem",
        {left_t, left_t1, stereo_t.disparity, stereo_t.features, stereo_t1.disparity, stereo_t1.features, intrinsics,
         baseline},
        {"left_t", "left_t1", "disparity_t", "features_t", "disparity_t1", "features_t1", "intrinsics", "baseline_m"},
        [&](torch::jit::Stack s) {
          auto in = pair_inputs(s);
          in.solve = false;
          return problem_tuple(network->forward_with_stereo(in, stereo_at(s, 2), stereo_at(s, 4)));
        });
  // Each frame's work once: its stereo and its flow CNN features (`frame`), which
  // frame_pair_problem then takes for both frames instead of running the flow backbone on two
  // images per pair.
  trace("frame", {left_t, right_t}, {"left", "right"}, [&](torch::jit::Stack s) {
    const auto match = network->match_stereo(s[0].toTensor(), s[1].toTensor());
    const auto flow_features = network->flow_features(s[0].toTensor());
    return torch::jit::Stack{c10::ivalue::Tuple::create({match.disparity, match.features, flow_features})};
  });
  const auto flow_features_t = as_traced([&] { return network->flow_features(left_t); });
  const auto flow_features_t1 = as_traced([&] { return network->flow_features(left_t1); });
  trace("frame_pair_problem",
        {left_t, left_t1, stereo_t.disparity, stereo_t.features, flow_features_t, stereo_t1.disparity,
         stereo_t1.features, flow_features_t1, intrinsics, baseline},
        {"left_t", "left_t1", "disparity_t", "features_t", "flow_features_t", "disparity_t1", "features_t1",
         "flow_features_t1", "intrinsics", "baseline_m"},
        [&](torch::jit::Stack s) {
          model::SfvoInputs in;
          in.left_t = s[0].toTensor();
          in.left_t1 = s[1].toTensor();
          in.flow_features_t = s[4].toTensor();
          in.flow_features_t1 = s[7].toTensor();
          in.intrinsics = s[8].toTensor();
          in.baseline_m = s[9].toTensor();
          in.solve = false;
          return problem_tuple(
              network->forward_with_stereo(in, {s[2].toTensor(), s[3].toTensor()}, {s[5].toTensor(), s[6].toTensor()}));
        });
  module.register_attribute("precision", c10::StringType::get(), to_string(options.precision));
  module.register_attribute("norm_kernels", c10::StringType::get(), std::string(options.norm_kernels ? "sfvo" : "libtorch"));
  module.register_attribute("weights_dtype", c10::StringType::get(),
                            std::string(options.half_weights ? "float16" : "float32"));
  if (options.half_weights) store_weights_as_half(module);
  return module;
}

namespace {

// The resolved config and solver K of an exported model (sfvo_export), or nullopt for any other
// file: an export can be exported again, with what a newer build traces.
std::optional<std::pair<std::string, int>> exported_config(const std::string& path) {
  verify_zip_file_checksums(path);
  unimatch::register_norm_operators();  // an export that holds the fused norms calls them
  torch::jit::Module exported;
  try {
    exported = torch::jit::load(path, torch::kCPU);
  } catch (const std::exception&) {  // c10::Error among them: not TorchScript
    return std::nullopt;
  }
  if (!exported.hasattr("sfvo_format_version")) return std::nullopt;
  if (!exported.hasattr("sfvo_config") || !exported.attr("sfvo_config").isString()) {
    throw_input_error(path, "sfvo_config: expected the exported model's resolved config, got none");
  }
  const int iterations = exported.hasattr("solver_iterations") && exported.attr("solver_iterations").isInt()
                             ? static_cast<int>(exported.attr("solver_iterations").toInt())
                             : 0;
  return std::make_pair(exported.attr("sfvo_config").toStringRef(), iterations);
}

}  // namespace

model::SfvoNetwork network_from_checkpoint(const std::string& path, std::string* config_json, int solver_iterations) {
  std::string resolved;
  std::optional<training::CheckpointContents> contents;
  if (const auto exported = exported_config(path)) {
    resolved = exported->first;
    if (solver_iterations <= 0) solver_iterations = exported->second;
  } else {
    contents = training::read_checkpoint(path);
    const auto found = contents->strings.find("config/resolved");
    if (found != contents->strings.end()) resolved = found->second;
  }
  if (resolved.empty()) throw_input_error(path, "config/resolved: expected the run's resolved config, got none");
  config::ExperimentConfig config;
  try {
    config = config::parse_experiment_config(config::Json::parse(resolved), path + " (config/resolved)");
  } catch (const config::Json::exception& e) {
    throw_input_error(path, std::string("config/resolved: expected JSON, got: ") + e.what());
  }
  if (solver_iterations > 0) config.solver.iterations = solver_iterations;
  config::validate(config, path + " (config/resolved)");
  model::SfvoNetwork network(config.model, config.solver);
  if (contents) {
    training::load_checkpoint_weights(*contents, path, *network);
  } else {
    training::load_checkpoint_weights(path, *network);  // an export's weights, float16 ones widened
  }
  if (config_json != nullptr) *config_json = resolved;
  return network;
}

model::SfvoNetwork untrained_network(const std::string& config_path, std::string* config_json, int solver_iterations) {
  auto config = config::load_experiment_config(config_path);
  if (solver_iterations > 0) config.solver.iterations = solver_iterations;
  torch::manual_seed(static_cast<uint64_t>(config.training.seed));
  model::SfvoNetwork network(config.model, config.solver);
  if (config_json != nullptr) *config_json = config::to_json(config).dump(2);
  return network;
}

std::pair<int64_t, int64_t> trained_input_size(const std::string& config_json) {
  const auto config = config::parse_experiment_config(config::Json::parse(config_json, nullptr, false), "config/resolved");
  return {config.data.samples.height, config.data.samples.width};
}

void save_module(torch::jit::Module& module, const std::string& path) {
  write_file_atomically(path, [&](std::ostream& out) { module.save(out); });
}

}  // namespace sfvo::deploy
