#include "sfvo/pipeline/model_file.h"

#include <ATen/Context.h>
#include <torch/script.h>

#include <filesystem>
#include <stdexcept>

#include "sfvo/core/error.h"
#include "sfvo/core/finite_check.h"
#include "sfvo/core/zip_checksums.h"
#include "sfvo/model/unimatch/norm_operators.h"
#include "sfvo/solver/pnp.h"

namespace sfvo::pipeline {

namespace {

[[noreturn]] void refuse_unreadable(const std::string& path, std::string reason) {
  // The first line says what was wrong; the rest is a C++ backtrace or the code around the fault.
  reason = reason.substr(0, reason.find('\n'));
  throw_input_error(path, 0, "a TorchScript SFVO model (torch.jit.save archive)",
                    "a file TorchScript cannot read (" + reason + ")");
}

// Read on the CPU: the attributes are checked before anything is moved to a device.
torch::jit::Module read_torchscript(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw_input_error(path, "model file not found");
  verify_zip_file_checksums(path);
  // An export made with ExportOptions::norm_kernels calls sfvo:: operators, which TorchScript
  // resolves as it loads the code.
  unimatch::register_norm_operators();
  try {
    return torch::jit::load(path, torch::kCPU);
  } catch (const c10::Error& e) {
    refuse_unreadable(path, e.what_without_backtrace());
  } catch (const std::exception& e) {  // damaged code fails in TorchScript's parser (ErrorReport)
    refuse_unreadable(path, e.what());
  }
}

int64_t check_format_version(const torch::jit::Module& module, const std::string& path) {
  if (!module.hasattr("sfvo_format_version")) {
    throw_input_error(path, 0, "an SFVO model (a TorchScript module with the attribute sfvo_format_version)",
                      "a TorchScript module without it: not an SFVO model");
  }
  const auto value = module.attr("sfvo_format_version");
  if (!value.isInt()) {
    throw_input_error(path, 0, "an integer sfvo_format_version", "an attribute of type " + value.tagKind());
  }
  const int64_t version = value.toInt();
  if (version != kSfvoFormatVersion) {
    throw_input_error(path, 0, "sfvo_format_version " + std::to_string(kSfvoFormatVersion) + " (this build)",
                      "version " + std::to_string(version));
  }
  return version;
}

c10::IValue attribute(const torch::jit::Module& module, const std::string& path, const std::string& name,
                      bool (c10::IValue::*is)() const, const char* type) {
  if (!module.hasattr(name)) throw_input_error(path, 0, "the model attribute " + name, "none (an incomplete export)");
  auto value = module.attr(name);
  if (!(value.*is)()) throw_input_error(path, 0, name + " of type " + type, "type " + value.tagKind());
  return value;
}

// The traced solver's options where the export records them (with pair_problem), else none.
std::optional<PnpOptions> solver_options(const torch::jit::Module& m, const std::string& path,
                                         const SfvoModelFile& model) {
  if (!m.find_method("pair_problem")) return std::nullopt;
  PnpOptions options;
  options.mode = model.solver_mode;
  options.iterations = static_cast<int>(model.solver_iterations);
  options.min_correspondences =
      static_cast<int>(attribute(m, path, "solver_min_correspondences", &c10::IValue::isInt, "int").toInt());
  options.relative_damping = attribute(m, path, "solver_relative_damping", &c10::IValue::isDouble, "float").toDouble();
  options.rank_tolerance = attribute(m, path, "solver_rank_tolerance", &c10::IValue::isDouble, "float").toDouble();
  options.condition_tolerance =
      attribute(m, path, "solver_condition_tolerance", &c10::IValue::isDouble, "float").toDouble();
  const std::string wahba = attribute(m, path, "solver_wahba", &c10::IValue::isString, "str").toStringRef();
  try {
    options.wahba = wahba_method_from_string(wahba);
    options.validate();
  } catch (const std::invalid_argument& e) {
    throw_input_error(path, 0, "valid solver options", e.what());
  }
  return options;
}

}  // namespace

int64_t check_sfvo_model(const std::string& path) { return check_format_version(read_torchscript(path), path); }

SfvoModelFile load_sfvo_model(const std::string& path, const torch::Device& device) {
  SfvoModelFile model;
  model.module = read_torchscript(path);
  check_format_version(model.module, path);
  model.module.eval();
  const auto& m = model.module;
  model.input_height = attribute(m, path, "input_height", &c10::IValue::isInt, "int").toInt();
  model.input_width = attribute(m, path, "input_width", &c10::IValue::isInt, "int").toInt();
  model.size_divisor = attribute(m, path, "size_divisor", &c10::IValue::isInt, "int").toInt();
  model.solver_iterations = attribute(m, path, "solver_iterations", &c10::IValue::isInt, "int").toInt();
  model.min_disparity = attribute(m, path, "min_disparity", &c10::IValue::isDouble, "float").toDouble();
  model.config_json = attribute(m, path, "sfvo_config", &c10::IValue::isString, "str").toStringRef();
  for (const char* method : {"stereo", "pair"}) {
    if (!m.find_method(method)) throw_input_error(path, 0, std::string("the model method ") + method, "none (an older export)");
  }
  model.device = attribute(m, path, "device", &c10::IValue::isString, "str").toStringRef();
  const std::string wanted = device.is_cuda() ? "cuda" : "cpu";
  if (model.device != wanted) {
    throw_input_error(path, 0, "a model exported for " + wanted + " (sfvo_export --device " + wanted + ")",
                      "one exported for " + model.device);
  }
  if (m.hasattr("attention_dtype")) {
    model.attention_dtype = attribute(m, path, "attention_dtype", &c10::IValue::isString, "str").toStringRef();
    if (model.attention_dtype != "float32" && model.attention_dtype != "float16") {
      throw_input_error(path, 0, "attention_dtype float32 or float16", "'" + model.attention_dtype + "'");
    }
  }
  if (m.hasattr("precision")) {
    model.precision = attribute(m, path, "precision", &c10::IValue::isString, "str").toStringRef();
    if (model.precision != "float32" && model.precision != "bfloat16" && model.precision != "float16") {
      throw_input_error(path, 0, "precision float32, bfloat16 or float16", "'" + model.precision + "'");
    }
  }
  if (m.hasattr("norm_kernels")) {
    model.norm_kernels = attribute(m, path, "norm_kernels", &c10::IValue::isString, "str").toStringRef();
    if (model.norm_kernels != "libtorch" && model.norm_kernels != "sfvo") {
      throw_input_error(path, 0, "norm_kernels libtorch or sfvo", "'" + model.norm_kernels + "'");
    }
  }
  // Strict float32 asked for (TF32 off) cannot be had from a trace that holds float16 attention.
  if (model.attention_dtype == "float16" && device.is_cuda() && !at::globalContext().allowTF32CuBLAS()) {
    throw_input_error(path, 0, "a model traced in strict float32 (sfvo_export --no-tf32) while TF32 is off",
                      "one whose attention runs in float16");
  }
  const std::string mode = attribute(m, path, "solver_mode", &c10::IValue::isString, "str").toStringRef();
  if (mode != "decoupled" && mode != "coupled") throw_input_error(path, 0, "solver_mode decoupled or coupled", "'" + mode + "'");
  model.solver_mode = pnp_mode_from_string(mode);
  model.solver = solver_options(m, path, model);
  if (model.input_height <= 0 || model.input_width <= 0 || model.size_divisor <= 0 ||
      model.input_height % model.size_divisor != 0 || model.input_width % model.size_divisor != 0) {
    throw_input_error(path, 0, "a positive input size that is a multiple of size_divisor",
                      std::to_string(model.input_width) + "x" + std::to_string(model.input_height) + " (divisor " +
                          std::to_string(model.size_divisor) + ")");
  }
  // A float16 export reads its weights through casts to fp32; casting them back once here makes
  // those casts no-ops.
  const std::string weights = m.hasattr("weights_dtype")
                                  ? attribute(m, path, "weights_dtype", &c10::IValue::isString, "str").toStringRef()
                                  : std::string("float32");
  if (weights != "float32" && weights != "float16") {
    throw_input_error(path, 0, "weights_dtype float32 or float16", "'" + weights + "'");
  }
  if (weights == "float16") {
    for (const auto& slot : model.module.named_attributes(/*recurse=*/false)) {
      if (slot.value.isTensor() && slot.value.toTensor().scalar_type() == torch::kHalf) {
        model.module._ivalue()->setAttr(slot.name, slot.value.toTensor().to(torch::kFloat));
      }
    }
  }
  for (const auto& parameter : model.module.named_parameters(/*recurse=*/false)) {
    require_finite(path, parameter.name, parameter.value, "a damaged file?");
  }
  model.module.to(device);
  return model;
}

namespace {

class TorchScriptNetwork final : public CorrespondenceNetwork {
 public:
  explicit TorchScriptNetwork(SfvoModelFile model) : model_(std::move(model)) {
    if (model_.solver) solver_ = PnpSolver(*model_.solver);
    // Newer exports also compute each frame's flow features once, with its stereo.
    per_frame_flow_features_ =
        solver_ && model_.module.find_method("frame") && model_.module.find_method("frame_pair_problem");
  }

  StereoState stereo(const torch::Tensor& left, const torch::Tensor& right) override {
    const char* method = per_frame_flow_features_ ? "frame" : "stereo";
    const size_t count = per_frame_flow_features_ ? 3 : 2;
    const auto out = model_.module.get_method(method)({left, right});
    TORCH_CHECK(out.isTuple() && out.toTupleRef().elements().size() == count, "SFVO model: expected a ", count,
                "-tuple from ", method, ", got ", out.tagKind());
    // A vector, not the tuple's elements: GCC 12 takes a 3-tuple's inline storage for every
    // tuple of this file and warns on each index past it (-Warray-bounds).
    const auto e = out.toTupleRef().elements().vec();
    return {e[0].toTensor(), e[1].toTensor(), count == 3 ? e[2].toTensor() : torch::Tensor()};
  }

  NetworkFields pair(const NetworkInputs& in, const StereoState& t, const StereoState& t1) override {
    const auto options = in.left_t.options();
    const auto R_init = in.R_init.defined() ? in.R_init.to(options) : torch::eye(3, options).unsqueeze(0);
    const auto t_init = in.t_init.defined() ? in.t_init.to(options) : torch::zeros({1, 3}, options);
    if (solver_) return solve_pair_problem(in, t, t1, R_init, t_init);
    const auto output = model_.module.get_method("pair")({in.left_t, in.left_t1, t.disparity, t.features, t1.disparity,
                                                          t1.features, in.intrinsics, in.baseline_m, R_init, t_init});
    TORCH_CHECK(output.isTuple() && output.toTupleRef().elements().size() == 12,
                "SFVO model: expected a 12-tuple from pair, got ", output.tagKind());
    const auto e = output.toTupleRef().elements().vec();
    NetworkFields f;
    f.R_next_cur = e[0].toTensor();
    f.t_next_cur = e[1].toTensor();
    f.pose_valid = e[2].toTensor();
    f.disparity_t = e[3].toTensor();
    f.disparity_t1 = e[4].toTensor();
    f.flow_forward = e[5].toTensor();
    f.flow_backward = e[6].toTensor();
    f.intrinsics = e[7].toTensor();
    f.rotation_forward = e[8].toTensor();
    f.rotation_backward = e[10].toTensor();
    if (model_.solver_mode == PnpMode::kDecoupled) {
      f.translation_forward = e[9].toTensor();
      f.translation_backward = e[11].toTensor();
    }
    return f;
  }

 private:
  NetworkFields solve_pair_problem(const NetworkInputs& in, const StereoState& t, const StereoState& t1,
                                   const torch::Tensor& R_init, const torch::Tensor& t_init) {
    const bool given = per_frame_flow_features_ && t.flow_features.defined() && t1.flow_features.defined();
    const auto output =
        given ? model_.module.get_method("frame_pair_problem")({in.left_t, in.left_t1, t.disparity, t.features,
                                                                t.flow_features, t1.disparity, t1.features,
                                                                t1.flow_features, in.intrinsics, in.baseline_m})
              : model_.module.get_method("pair_problem")({in.left_t, in.left_t1, t.disparity, t.features, t1.disparity,
                                                          t1.features, in.intrinsics, in.baseline_m});
    TORCH_CHECK(output.isTuple() && output.toTupleRef().elements().size() == 15, "SFVO model: expected a 15-tuple from ",
                given ? "frame_pair_problem" : "pair_problem", ", got ", output.tagKind());
    const auto e = output.toTupleRef().elements().vec();
    NetworkFields f;
    f.disparity_t = e[0].toTensor();
    f.disparity_t1 = e[1].toTensor();
    f.flow_forward = e[2].toTensor();
    f.flow_backward = e[3].toTensor();
    f.intrinsics = e[4].toTensor();
    f.rotation_forward = e[5].toTensor();
    f.rotation_backward = e[7].toTensor();
    const bool decoupled = model_.solver_mode == PnpMode::kDecoupled;
    if (decoupled) {
      f.translation_forward = e[6].toTensor();
      f.translation_backward = e[8].toTensor();
    }
    // The problem exactly as the network hands it to its solver (model::pnp_problem).
    auto direction = [&](size_t first, const torch::Tensor& rotation, const torch::Tensor& translation) {
      return Correspondences::weighted_by_maps(e[first].toTensor(), e[first + 1].toTensor(), e[first + 2].toTensor(),
                                               rotation, translation);
    };
    PnpProblem problem;
    problem.forward = direction(9, f.rotation_forward, f.translation_forward);
    problem.backward = direction(12, f.rotation_backward, f.translation_backward);
    const auto solution = solver_->forward(problem, R_init, t_init);
    f.R_next_cur = solution.R_next_cur;
    f.t_next_cur = solution.t_next_cur;
    f.pose_valid = solution.valid;
    return f;
  }

  SfvoModelFile model_;
  PnpSolver solver_{nullptr};
  bool per_frame_flow_features_ = false;  ///< stereo() calls `frame`, pair() frame_pair_problem
};

}  // namespace

std::shared_ptr<CorrespondenceNetwork> torchscript_network(SfvoModelFile model) {
  return std::make_shared<TorchScriptNetwork>(std::move(model));
}

}  // namespace sfvo::pipeline
