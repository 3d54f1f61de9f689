#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "sfvo/checkpoint/state_dict.h"

namespace sfvo::checkpoint {

/// What load_into found, by key name.
struct LoadReport {
  std::vector<std::string> missing;     ///< in the module, not in the checkpoint
  std::vector<std::string> unexpected;  ///< in the checkpoint, not in the module
  std::vector<std::string> mismatched;  ///< "name: expected [..] float, got [..] half"
  std::vector<std::string> loaded;

  bool complete() const { return missing.empty() && unexpected.empty() && mismatched.empty(); }
  /// One line: "3 missing (a, b, c); 1 unexpected (d); ..." (at most 8 names per list).
  std::string summary() const;
};

/// Copies the checkpoint's tensors into the module's parameters and buffers of the same name
/// (under no_grad, onto each parameter's device and dtype). Floating-point tensors convert to the
/// parameter's dtype; other dtypes must match. Strict (the default): any missing, unexpected or
/// mis-shaped key is an InputError "<source>: ..." naming them, and nothing is copied.
/// Non-strict: loads what matches and returns the report.
LoadReport load_into(torch::nn::Module& module, const StateDict& state, const std::string& source,
                     bool strict = true);

}  // namespace sfvo::checkpoint
