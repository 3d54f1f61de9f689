#pragma once

#include <torch/torch.h>

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace sfvo::checkpoint {

/// Named tensors in file order plus scalar metadata, from any checkpoint format SFVO reads.
struct StateDict {
  std::vector<std::pair<std::string, torch::Tensor>> entries;
  /// "torch.save" (an official/PyTorch checkpoint) or "sfvo" (written by save_state_dict).
  std::string format;
  /// Top-level scalars beside the weights ("step", "epoch", ...) and, for sfvo files, what the
  /// writer recorded ("task", ...); values as text.
  std::map<std::string, std::string> metadata;

  /// The tensor named `name`, or nullptr.
  const torch::Tensor* find(const std::string& name) const;
};

/// Reads a checkpoint, detecting its format:
/// - a torch.save zip (PyTorch >= 1.6, what the official UniMatch checkpoints are): the state dict
///   under 'model' (or 'state_dict'), else the top-level dict itself; read by the strict pickle
///   reader, never executing anything;
/// - an SFVO checkpoint written by save_state_dict (a torch::serialize archive, trusted input);
/// - a training checkpoint of sfvo/training (its "model/" weights, names without the prefix).
/// Tensors are on the CPU. Throws InputError naming the file for anything else, including legacy
/// (pre-1.6) torch.save files, truncated or corrupted archives and non-tensor state-dict entries.
StateDict load_state_dict(const std::string& path);

/// load_state_dict for a checkpoint held in memory; `source` names it in errors.
StateDict load_state_dict_from_memory(const std::string& bytes, const std::string& source);

/// Writes `state` (plus its metadata) in the SFVO format, atomically. Tensors may be on any device.
void save_state_dict(const std::string& path, const StateDict& state);

/// The module's parameters and buffers, named as named_parameters()/named_buffers() name them.
StateDict state_dict_of(const torch::nn::Module& module);

}  // namespace sfvo::checkpoint
