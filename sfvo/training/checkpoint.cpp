#include "sfvo/training/checkpoint.h"

#include <torch/script.h>

#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <type_traits>

#include "sfvo/core/atomic_file.h"
#include "sfvo/core/error.h"
#include "sfvo/core/exported_names.h"
#include "sfvo/core/finite_check.h"
#include "sfvo/core/torch_compat.h"
#include "sfvo/core/zip_checksums.h"

namespace sfvo::training {
namespace {

// The optimizer's state map is keyed by a string of the TensorImpl address in LibTorch 1.13 and by
// the address itself in later versions; the key type picks the form.
template <class Map>
typename Map::key_type state_key(const torch::Tensor& parameter) {
  if constexpr (std::is_same_v<typename Map::key_type, std::string>) {
    std::ostringstream key;  // what LibTorch 1.13's optimizers use (c10::guts::to_string of the pointer)
    key << parameter.unsafeGetTensorImpl();
    return key.str();
  } else {
    return parameter.unsafeGetTensorImpl();
  }
}

std::string shape_text(const torch::Tensor& t) {
  std::string text = "[";
  for (int64_t i = 0; i < t.dim(); ++i) text += (i ? ", " : "") + std::to_string(t.size(i));
  return text + "] " + std::string(c10::toString(t.scalar_type()));
}

struct Entries {
  std::map<std::string, std::string> strings;
  std::map<std::string, int64_t> integers;
  std::map<std::string, double> floats;
  std::map<std::string, torch::Tensor> tensors;
};

struct Reader {
  std::string path;
  Entries entries;

  [[noreturn]] void missing(const std::string& key) const { throw_input_error(path, key + ": missing from the checkpoint"); }
  const std::string& string(const std::string& key) const {
    const auto it = entries.strings.find(key);
    if (it == entries.strings.end()) missing(key);
    return it->second;
  }
  int64_t integer(const std::string& key) const {
    const auto it = entries.integers.find(key);
    if (it == entries.integers.end()) missing(key);
    return it->second;
  }
  double floating(const std::string& key) const {
    const auto it = entries.floats.find(key);
    if (it == entries.floats.end()) missing(key);
    return it->second;
  }
  const torch::Tensor& tensor(const std::string& key) const {
    const auto it = entries.tensors.find(key);
    if (it == entries.tensors.end()) missing(key);
    return it->second;
  }
  /// The tensor `key`, checked against the shape and dtype of `like`.
  const torch::Tensor& tensor_like(const std::string& key, const torch::Tensor& like) const {
    const torch::Tensor& t = tensor(key);
    if (!t.sizes().equals(like.sizes()) || t.scalar_type() != like.scalar_type()) {
      throw_input_error(path, key + ": expected " + shape_text(like) + ", got " + shape_text(t));
    }
    return t;
  }
};

c10::IValue as_dict_ivalue(const Entries& e, int which) {
  switch (which) {
    case 0: {
      c10::Dict<std::string, std::string> d;
      for (const auto& [k, v] : e.strings) d.insert(k, v);
      return d;
    }
    case 1: {
      c10::Dict<std::string, int64_t> d;
      for (const auto& [k, v] : e.integers) d.insert(k, v);
      return d;
    }
    case 2: {
      c10::Dict<std::string, double> d;
      for (const auto& [k, v] : e.floats) d.insert(k, v);
      return d;
    }
    default: {
      c10::Dict<std::string, at::Tensor> d;
      for (const auto& [k, v] : e.tensors) d.insert(k, v);
      return d;
    }
  }
}

const char* kDictNames[] = {"strings", "integers", "floats", "tensors"};

// read_entries for a file whose CRC-32s the caller has checked.
Reader read_entries_after_crc_check(const std::string& path) {
  Reader reader{path, {}};
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path);
  } catch (const c10::Error& error) {
    throw_input_error(path, std::string("cannot read as a torch archive (is it an sfvo checkpoint?): ") + error.what_without_backtrace());
  }
  for (int which = 0; which < 4; ++which) {
    c10::IValue value;
    bool found = false;
    try {
      found = archive.try_read(kDictNames[which], value);
    } catch (const c10::Error&) {
      found = false;
    }
    if (!found) throw_input_error(path, std::string(kDictNames[which]) + ": expected a dictionary, got none (not an sfvo checkpoint)");
    if (!value.isGenericDict()) throw_input_error(path, std::string(kDictNames[which]) + ": expected a dictionary, got " + value.tagKind());
    for (const auto& item : value.toGenericDict()) {
      if (!item.key().isString()) throw_input_error(path, std::string(kDictNames[which]) + ": expected string keys");
      const std::string key = item.key().toStringRef();
      const c10::IValue& v = item.value();
      const std::string where = std::string(kDictNames[which]) + "/" + key;
      switch (which) {
        case 0:
          if (!v.isString()) throw_input_error(path, where + ": expected a string, got " + v.tagKind());
          reader.entries.strings[key] = v.toStringRef();
          break;
        case 1:
          if (!v.isInt()) throw_input_error(path, where + ": expected an integer, got " + v.tagKind());
          reader.entries.integers[key] = v.toInt();
          break;
        case 2:
          if (!v.isDouble()) throw_input_error(path, where + ": expected a float, got " + v.tagKind());
          reader.entries.floats[key] = v.toDouble();
          break;
        default:
          if (!v.isTensor()) throw_input_error(path, where + ": expected a tensor, got " + v.tagKind());
          reader.entries.tensors[key] = v.toTensor();
      }
    }
  }
  const std::string format = reader.string("meta/format");
  if (format != "sfvo-checkpoint") throw_input_error(path, "meta/format: expected \"sfvo-checkpoint\", got \"" + format + "\"");
  const int64_t version = reader.integer("meta/version");
  if (version != kCheckpointVersion) {
    throw_input_error(path, "meta/version: expected " + std::to_string(kCheckpointVersion) + ", got " + std::to_string(version));
  }
  return reader;
}

Reader read_entries(const std::string& path) {
  verify_zip_file_checksums(path);
  return read_entries_after_crc_check(path);
}

// The trainer skips non-finite steps, so a checkpoint it wrote never holds NaN or inf.
const char* const kNonFiniteCause = "a damaged file, or a run that diverged";

// Checks every model entry before anything is copied, so a bad file leaves the module untouched.
void restore_model(const Reader& reader, torch::nn::Module& module, const std::vector<std::string>& prefixes = {}) {
  std::vector<std::pair<torch::Tensor, const torch::Tensor*>> copies;
  std::set<std::string> expected;
  std::set<std::string> used_prefixes;
  auto selected = [&](const std::string& name) {
    if (prefixes.empty()) return true;
    for (const auto& p : prefixes) {
      if (name.rfind(p, 0) == 0) return used_prefixes.insert(p), true;
    }
    return false;
  };
  // Buffers are not checked for finite values: a mask may hold -inf by design.
  auto expect = [&](const std::string& name, const torch::Tensor& value, bool parameter) {
    if (!selected(name)) return;
    const std::string key = "model/" + name;
    expected.insert(key);
    const torch::Tensor& stored = reader.tensor_like(key, value);
    if (parameter) require_finite(reader.path, key, stored, kNonFiniteCause);
    copies.emplace_back(value, &stored);
  };
  for (const auto& item : module.named_parameters(true)) expect(item.key(), item.value(), true);
  for (const auto& item : module.named_buffers(true)) expect(item.key(), item.value(), false);
  for (const auto& p : prefixes) {
    if (used_prefixes.count(p) == 0) {
      throw_input_error(reader.path, "init prefix \"" + p + "\": expected parameters of the module under it, got none");
    }
  }
  for (const auto& [key, value] : reader.entries.tensors) {
    if (!prefixes.empty()) break;  // a partial load ignores what it did not select
    if (key.rfind("model/", 0) == 0 && expected.count(key) == 0) {
      throw_input_error(reader.path, key + ": expected no such tensor (the module has no parameter or buffer \"" +
                                         key.substr(6) + "\"), got " + shape_text(value));
    }
  }
  torch::NoGradGuard no_grad;
  for (auto& [target, source] : copies) target.copy_(*source);
}

}  // namespace

RngState capture_rng_state() {
  RngState state;
  state.cpu = at::detail::getDefaultCPUGenerator().get_state();
  if (compat::cuda_available()) {
    for (int64_t i = 0; i < static_cast<int64_t>(torch::cuda::device_count()); ++i) {
      state.cuda.push_back(at::globalContext().defaultGenerator(torch::Device(torch::kCUDA, i)).get_state());
    }
  }
  return state;
}

void restore_rng_state(const RngState& state) {
  if (state.cpu.defined()) {
    at::Generator generator = at::detail::getDefaultCPUGenerator();
    std::lock_guard<std::mutex> lock(generator.mutex());
    generator.set_state(state.cpu);
  }
  if (compat::cuda_available()) {
    const size_t n = std::min<size_t>(state.cuda.size(), torch::cuda::device_count());
    for (size_t i = 0; i < n; ++i) {
      at::Generator generator = at::globalContext().defaultGenerator(torch::Device(torch::kCUDA, static_cast<int64_t>(i)));
      std::lock_guard<std::mutex> lock(generator.mutex());
      generator.set_state(state.cuda[i]);
    }
  }
}

void save_checkpoint(const std::string& path, const torch::nn::Module& module, const torch::optim::AdamW* optimizer,
                     const TrainingProgress& progress) {
  Entries e;
  e.strings["meta/format"] = "sfvo-checkpoint";
  e.strings["meta/torch_version"] = compat::torch_version();
  e.strings["config/resolved"] = progress.resolved_config;
  e.strings["scheduler/type"] = progress.scheduler_type;
  e.integers["meta/version"] = kCheckpointVersion;
  e.integers["meta/step"] = progress.step;
  e.integers["meta/epoch"] = progress.epoch;
  e.integers["meta/batch_in_epoch"] = progress.batch_in_epoch;
  e.integers["meta/iteration"] = progress.iteration;
  e.integers["meta/consecutive_nonfinite"] = progress.consecutive_nonfinite;
  e.integers["meta/data_seed"] = progress.data_seed;
  e.integers["meta/world_size"] = progress.world_size;
  e.integers["meta/log_lines"] = progress.log_lines;
  e.integers["scheduler/step"] = progress.step;
  e.floats["meta/loss_scale"] = progress.loss_scale;
  auto cpu = [](const torch::Tensor& t) { return t.detach().to(torch::kCPU).clone(); };
  for (const auto& item : module.named_parameters(true)) e.tensors["model/" + item.key()] = cpu(item.value());
  for (const auto& item : module.named_buffers(true)) e.tensors["model/" + item.key()] = cpu(item.value());
  if (optimizer != nullptr) {
    e.strings["optimizer/type"] = "adamw";
    const auto& states = optimizer->state();
    using Map = std::decay_t<decltype(states)>;
    for (const auto& item : module.named_parameters(true)) {
      const auto it = states.find(state_key<Map>(item.value()));
      if (it == states.end()) continue;  // frozen, or no step taken yet
      const auto& s = static_cast<const torch::optim::AdamWParamState&>(*it->second);
      const std::string prefix = "optimizer/" + item.key() + "/";
      e.integers[prefix + "step"] = s.step();
      e.tensors[prefix + "exp_avg"] = cpu(s.exp_avg());
      e.tensors[prefix + "exp_avg_sq"] = cpu(s.exp_avg_sq());
      if (s.max_exp_avg_sq().defined()) e.tensors[prefix + "max_exp_avg_sq"] = cpu(s.max_exp_avg_sq());
    }
  }
  const RngState rng = capture_rng_state();
  e.tensors["rng/torch_cpu"] = rng.cpu;
  for (size_t i = 0; i < rng.cuda.size(); ++i) e.tensors["rng/cuda/" + std::to_string(i)] = rng.cuda[i];

  torch::serialize::OutputArchive archive;
  for (int which = 0; which < 4; ++which) archive.write(kDictNames[which], as_dict_ivalue(e, which));
  // Serialised in memory first: the archive writer cannot report a failing stream cleanly (it
  // would throw from a destructor), and a disk-full error must stay an InputError.
  std::ostringstream buffer;
  archive.save_to(buffer);
  const std::string bytes = buffer.str();
  write_file_atomically(path, [&](std::ostream& out) { out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); });
}

TrainingProgress load_checkpoint(const std::string& path, torch::nn::Module& module, torch::optim::AdamW* optimizer,
                                 bool restore_rng) {
  const Reader reader = read_entries(path);
  TrainingProgress progress;
  progress.step = reader.integer("meta/step");
  progress.epoch = reader.integer("meta/epoch");
  progress.batch_in_epoch = reader.integer("meta/batch_in_epoch");
  progress.iteration = reader.integer("meta/iteration");
  progress.consecutive_nonfinite = reader.integer("meta/consecutive_nonfinite");
  progress.data_seed = reader.integer("meta/data_seed");
  progress.world_size = reader.integer("meta/world_size");
  progress.log_lines = reader.integer("meta/log_lines");
  progress.loss_scale = reader.floating("meta/loss_scale");
  progress.scheduler_type = reader.string("scheduler/type");
  progress.resolved_config = reader.string("config/resolved");
  if (progress.step < 0 || progress.epoch < 0 || progress.batch_in_epoch < 0 || progress.iteration < progress.step) {
    throw_input_error(path, "meta/step: expected 0 <= step <= iteration with epoch, batch_in_epoch >= 0, got step " +
                                std::to_string(progress.step) + ", iteration " + std::to_string(progress.iteration));
  }

  // Optimizer entries are checked before the module is touched, for the same reason.
  struct Pending {
    torch::Tensor parameter;
    int64_t step;
    torch::Tensor exp_avg, exp_avg_sq, max_exp_avg_sq;
  };
  std::vector<Pending> pending;
  if (optimizer != nullptr) {
    const std::string type = reader.string("optimizer/type");
    if (type != "adamw") throw_input_error(path, "optimizer/type: expected \"adamw\", got \"" + type + "\"");
    for (const auto& item : module.named_parameters(true)) {
      const std::string prefix = "optimizer/" + item.key() + "/";
      if (reader.entries.integers.count(prefix + "step") == 0) continue;
      Pending p{item.value(), reader.integer(prefix + "step"), {}, {}, {}};
      p.exp_avg = reader.tensor_like(prefix + "exp_avg", item.value());
      p.exp_avg_sq = reader.tensor_like(prefix + "exp_avg_sq", item.value());
      require_finite(path, prefix + "exp_avg", p.exp_avg, kNonFiniteCause);
      require_finite(path, prefix + "exp_avg_sq", p.exp_avg_sq, kNonFiniteCause);
      if (reader.entries.tensors.count(prefix + "max_exp_avg_sq")) {
        p.max_exp_avg_sq = reader.tensor_like(prefix + "max_exp_avg_sq", item.value());
      }
      pending.push_back(p);
    }
  }
  const torch::Tensor& cpu_rng = reader.tensor("rng/torch_cpu");
  if (cpu_rng.scalar_type() != torch::kUInt8 || cpu_rng.dim() != 1) {
    throw_input_error(path, "rng/torch_cpu: expected a 1-d uint8 tensor, got " + shape_text(cpu_rng));
  }

  restore_model(reader, module);
  if (optimizer != nullptr) {
    auto& states = optimizer->state();
    using Map = std::decay_t<decltype(states)>;
    states.clear();
    for (const Pending& p : pending) {
      auto state = std::make_unique<torch::optim::AdamWParamState>();
      const torch::Device device = p.parameter.device();
      state->step(p.step);
      state->exp_avg(p.exp_avg.to(device).clone());
      state->exp_avg_sq(p.exp_avg_sq.to(device).clone());
      if (p.max_exp_avg_sq.defined()) state->max_exp_avg_sq(p.max_exp_avg_sq.to(device).clone());
      states[state_key<Map>(p.parameter)] = std::move(state);
    }
  }
  if (restore_rng) {
    RngState rng;
    rng.cpu = cpu_rng;
    for (int64_t i = 0;; ++i) {
      const auto it = reader.entries.tensors.find("rng/cuda/" + std::to_string(i));
      if (it == reader.entries.tensors.end()) break;
      rng.cuda.push_back(it->second);
    }
    restore_rng_state(rng);
  }
  return progress;
}

CheckpointContents read_checkpoint(const std::string& path) {
  Reader reader = read_entries(path);
  return CheckpointContents{std::move(reader.entries.strings), std::move(reader.entries.integers),
                            std::move(reader.entries.floats), std::move(reader.entries.tensors)};
}

namespace {

// An exported model (sfvo_export) holds the network's parameters and buffers as its own, under
// exported_attribute_name and in float16 where it was exported so: read them as a checkpoint's model/
// entries, so that fine-tuning can start from a shipped model. Anything else: nullopt. The caller
// checks the file's CRC-32s first.
std::optional<Reader> read_exported_weights(const std::string& path) {
  torch::jit::Module exported;
  try {
    exported = torch::jit::load(path, torch::kCPU);
  } catch (const std::exception&) {  // c10::Error among them
    return std::nullopt;               // read_entries says what the file is not
  }
  if (!exported.hasattr("sfvo_format_version")) return std::nullopt;
  Reader reader{path, {}};
  auto add = [&](const std::string& attribute, const torch::Tensor& value) {
    const auto widened = value.scalar_type() == torch::kHalf ? value.to(torch::kFloat) : value;
    reader.entries.tensors["model/" + parameter_name_of_exported(attribute)] = widened.detach().clone();
  };
  for (const auto& p : exported.named_parameters(/*recurse=*/false)) add(p.name, p.value);
  for (const auto& b : exported.named_buffers(/*recurse=*/false)) add(b.name, b.value);
  if (reader.entries.tensors.empty()) throw_input_error(path, "an exported model with no weights: expected its parameters");
  return reader;
}

}  // namespace

void load_checkpoint_weights(const std::string& path, torch::nn::Module& module,
                             const std::vector<std::string>& prefixes) {
  verify_zip_file_checksums(path);
  if (auto exported = read_exported_weights(path)) {
    restore_model(*exported, module, prefixes);
    return;
  }
  restore_model(read_entries_after_crc_check(path), module, prefixes);
}

void load_checkpoint_weights(const CheckpointContents& contents, const std::string& path, torch::nn::Module& module,
                             const std::vector<std::string>& prefixes) {
  restore_model(Reader{path, Entries{contents.strings, contents.integers, contents.floats, contents.tensors}}, module,
                prefixes);
}

}  // namespace sfvo::training
