#include "sfvo/checkpoint/state_dict.h"

#include <caffe2/serialize/inline_container.h>

#include <fstream>
#include <functional>
#include <memory>
#include <sstream>

#include "sfvo/checkpoint/pickle.h"
#include "sfvo/checkpoint/tensor_records.h"
#include "sfvo/core/atomic_file.h"
#include "sfvo/core/error.h"
#include "sfvo/core/zip_checksums.h"

namespace sfvo::checkpoint {
namespace {

using Kind = PickleValue::Kind;
constexpr const char* kMetadataArchive = "sfvo_metadata";

std::string first_line(const std::string& text) {
  const auto end = text.find('\n');
  return end == std::string::npos ? text : text.substr(0, end);
}

std::string read_magic(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_input_error(path, "expected a readable checkpoint file, got a path that cannot be opened");
  char magic[4] = {0, 0, 0, 0};
  in.read(magic, 4);
  return std::string(magic, static_cast<size_t>(in.gcount()));
}

std::string scalar_text(const PickleValue& v) {
  switch (v.kind) {
    case Kind::kBool: return v.boolean ? "true" : "false";
    case Kind::kInt: return std::to_string(v.integer);
    case Kind::kFloat: {
      std::ostringstream s;
      s.precision(17);
      s << v.real;
      return s.str();
    }
    case Kind::kString: return v.text;
    default: return "";
  }
}

StateDict load_torch_save(caffe2::serialize::PyTorchStreamReader& reader, const std::string& path) {
  if (reader.hasRecord("byteorder")) {
    const auto [data, size] = reader.getRecord("byteorder");
    const std::string order(static_cast<const char*>(data.get()), size);
    if (order != "little") throw_input_error(path, "expected a little-endian checkpoint, got byteorder '" + order + "'");
  }
  const auto [pickle_data, pickle_size] = reader.getRecord("data.pkl");
  const auto document = parse_pickle(static_cast<const uint8_t*>(pickle_data.get()), pickle_size, path + ":data.pkl");
  const auto& root = document.at(document.root);
  if (root.kind != Kind::kDict) throw_input_error(path, std::string("expected a dict at the top level, got a ") + kind_name(root.kind));

  StateDict state;
  state.format = "torch.save";
  const PickleValue* weights = document.find(root, "model");
  if (!weights) weights = document.find(root, "state_dict");
  if (weights) {
    for (size_t i = 0; i + 1 < root.items.size(); i += 2) {
      const auto& key = document.at(root.items[i]);
      const std::string text = scalar_text(document.at(root.items[i + 1]));
      if (key.kind == Kind::kString && !text.empty()) state.metadata[key.text] = text;
    }
  } else {
    weights = &root;
  }
  if (weights->kind != Kind::kDict) throw_input_error(path, std::string("expected the state dict to be a dict, got a ") + kind_name(weights->kind));

  TensorMaterializer materializer(
      [&reader, &path](const std::string& key) {
        const std::string name = "data/" + key;
        if (!reader.hasRecord(name)) throw_input_error(path, "expected storage record '" + name + "', got no such record");
        auto [data, size] = reader.getRecord(name);
        auto owner = std::make_shared<at::DataPtr>(std::move(data));
        return Record{std::shared_ptr<const void>(owner, owner->get()), size};
      },
      path);
  for (size_t i = 0; i + 1 < weights->items.size(); i += 2) {
    const auto& key = document.at(weights->items[i]);
    if (key.kind != Kind::kString) throw_input_error(path, std::string("expected state-dict keys to be str, got a ") + kind_name(key.kind));
    state.entries.emplace_back(key.text, materializer.tensor(document, document.at(weights->items[i + 1]), key.text));
  }
  return state;
}

void flatten_archive(torch::serialize::InputArchive& archive, const std::string& prefix, StateDict& state) {
  for (const auto& key : archive.keys()) {
    if (prefix.empty() && key == kMetadataArchive) {
      torch::serialize::InputArchive meta;
      archive.read(key, meta);
      for (const auto& meta_key : meta.keys()) {
        c10::IValue value;
        meta.read(meta_key, value);
        if (value.isString()) state.metadata[meta_key] = value.toStringRef();
      }
      continue;
    }
    torch::Tensor tensor;
    if (archive.try_read(key, tensor) || archive.try_read(key, tensor, /*is_buffer=*/true)) {
      state.entries.emplace_back(prefix + key, tensor);
      continue;
    }
    torch::serialize::InputArchive nested;
    if (archive.try_read(key, nested)) flatten_archive(nested, prefix + key + ".", state);
  }
}

// A checkpoint of sfvo/training (docs/training.md): dictionaries "strings", "integers", "floats"
// and "tensors", the weights under "model/<name>". Its weights and scalar metadata are what an
// importer needs; optimizer and RNG state stay with the trainer's own loader.
void read_training_checkpoint(torch::serialize::InputArchive& archive, const c10::IValue& tensors,
                              const std::string& path, StateDict& state) {
  state.format = "sfvo-checkpoint";
  for (const char* name : {"strings", "integers", "floats"}) {
    c10::IValue dict;
    if (!archive.try_read(name, dict) || !dict.isGenericDict()) continue;
    for (const auto& item : dict.toGenericDict()) {
      if (!item.key().isString()) continue;
      const auto& value = item.value();
      std::string text;
      if (value.isString()) text = value.toStringRef();
      else if (value.isInt()) text = std::to_string(value.toInt());
      else if (value.isDouble()) text = std::to_string(value.toDouble());
      else continue;
      state.metadata[item.key().toStringRef()] = text;
    }
  }
  const auto format = state.metadata.find("meta/format");
  if (format == state.metadata.end() || format->second != "sfvo-checkpoint") {
    throw_input_error(path, "meta/format: expected \"sfvo-checkpoint\" in a training checkpoint, got none");
  }
  const std::string prefix = "model/";
  for (const auto& item : tensors.toGenericDict()) {
    if (!item.key().isString() || !item.value().isTensor()) {
      throw_input_error(path, "tensors: expected string keys and tensor values");
    }
    const std::string& key = item.key().toStringRef();
    if (key.compare(0, prefix.size(), prefix) == 0) state.entries.emplace_back(key.substr(prefix.size()), item.value().toTensor());
  }
}

}  // namespace

const torch::Tensor* StateDict::find(const std::string& name) const {
  for (const auto& entry : entries)
    if (entry.first == name) return &entry.second;
  return nullptr;
}

namespace {

// Format detection and the error mapping shared by the file and memory entry points. `open`
// makes a reader; `load_archive` reads an SFVO (TorchScript) archive.
StateDict load_detected(const std::string& magic, const std::string& path,
                        const std::function<std::unique_ptr<caffe2::serialize::PyTorchStreamReader>()>& open,
                        const std::function<void(torch::serialize::InputArchive&)>& load_archive) {
  if (magic.size() >= 2 && static_cast<unsigned char>(magic[0]) == 0x80 && magic[1] == 0x02) {
    throw_input_error(path, "expected a zip checkpoint (torch.save of PyTorch >= 1.6), got the legacy torch.save "
                            "format; re-save it with a current PyTorch");
  }
  if (magic != std::string("PK\x03\x04", 4)) {
    throw_input_error(path, "expected a checkpoint (a torch.save or SFVO zip archive), got a file that is not a zip archive");
  }
  try {
    const auto reader = open();
    // A TorchScript archive (what torch::serialize writes) has constants.pkl and code/; torch.save does not.
    if (reader->hasRecord("constants.pkl")) {
      torch::serialize::InputArchive archive;
      load_archive(archive);
      StateDict state;
      c10::IValue tensors;
      if (archive.try_read("tensors", tensors) && tensors.isGenericDict()) {
        read_training_checkpoint(archive, tensors, path, state);
        return state;
      }
      state.format = "sfvo";
      flatten_archive(archive, "", state);
      return state;
    }
    if (!reader->hasRecord("data.pkl")) throw_input_error(path, "expected a data.pkl record in the checkpoint, got none");
    return load_torch_save(*reader, path);
  } catch (const InputError&) {
    throw;
  } catch (const c10::Error& error) {
    throw_input_error(path, "expected a readable checkpoint archive, got: " + first_line(error.what_without_backtrace()));
  } catch (const std::bad_alloc&) {
    throw_input_error(path, "expected a checkpoint whose records fit in memory, got a record size that does not");
  }
}

}  // namespace

StateDict load_state_dict(const std::string& path) {
  verify_zip_file_checksums(path);
  return load_detected(
      read_magic(path), path, [&] { return std::make_unique<caffe2::serialize::PyTorchStreamReader>(path); },
      [&](torch::serialize::InputArchive& archive) { archive.load_from(path, torch::kCPU); });
}

StateDict load_state_dict_from_memory(const std::string& bytes, const std::string& source) {
  std::istringstream stream(bytes);
  verify_zip_checksums(stream, source);
  stream.clear();
  stream.seekg(0);
  return load_detected(
      bytes.substr(0, 4), source, [&] { return std::make_unique<caffe2::serialize::PyTorchStreamReader>(&stream); },
      [&](torch::serialize::InputArchive& archive) {
        std::istringstream copy(bytes);
        archive.load_from(copy, torch::kCPU);
      });
}

void save_state_dict(const std::string& path, const StateDict& state) {
  // Nested by the dots of the names, as torch::save(module) nests submodules.
  struct Node {
    std::map<std::string, torch::Tensor> tensors;
    std::map<std::string, Node> children;
  };
  Node root;
  for (const auto& [name, tensor] : state.entries) {
    Node* node = &root;
    size_t start = 0, dot;
    while ((dot = name.find('.', start)) != std::string::npos) {
      node = &node->children[name.substr(start, dot - start)];
      start = dot + 1;
    }
    node->tensors[name.substr(start)] = tensor.detach().to(torch::kCPU);
  }
  std::function<void(const Node&, torch::serialize::OutputArchive&)> write = [&](const Node& node, torch::serialize::OutputArchive& archive) {
    for (const auto& [key, tensor] : node.tensors) archive.write(key, tensor);
    for (const auto& [key, child] : node.children) {
      torch::serialize::OutputArchive nested;
      write(child, nested);
      archive.write(key, nested);
    }
  };
  torch::serialize::OutputArchive archive;
  write(root, archive);
  torch::serialize::OutputArchive meta;
  for (const auto& [key, value] : state.metadata) meta.write(key, c10::IValue(value));
  archive.write(kMetadataArchive, meta);
  write_file_atomically(path, [&](std::ostream& out) { archive.save_to(out); });
}

StateDict state_dict_of(const torch::nn::Module& module) {
  StateDict state;
  state.format = "sfvo";
  for (const auto& item : module.named_parameters()) state.entries.emplace_back(item.key(), item.value());
  for (const auto& item : module.named_buffers()) state.entries.emplace_back(item.key(), item.value());
  return state;
}

}  // namespace sfvo::checkpoint
