#pragma once

#include <torch/torch.h>

#include <string>
#include <utility>
#include <vector>

namespace sfvo::loss {

/// A loss and the named terms it is the sum of, in the order they were added (for logs).
/// Every tensor is a 0-dim scalar on the inputs' device; `total` carries the graph.
struct LossTerms {
  torch::Tensor total;
  std::vector<std::pair<std::string, torch::Tensor>> terms;

  /// Appends a term and adds it to total (which starts at the first term added).
  void add(const std::string& name, const torch::Tensor& value);
  /// Appends a diagnostic that is logged with the terms but not part of total (e.g. a failure rate).
  void record(const std::string& name, const torch::Tensor& value);
  /// Appends every term of `other` under "<prefix><name>" and adds its total.
  void add_all(const std::string& prefix, const LossTerms& other);
  /// The term called `name`; throws c10::Error listing the names when there is none.
  const torch::Tensor& term(const std::string& name) const;
};

}  // namespace sfvo::loss
