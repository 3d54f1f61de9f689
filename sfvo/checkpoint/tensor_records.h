#pragma once

#include <torch/torch.h>

#include <functional>
#include <map>
#include <memory>
#include <string>

#include "sfvo/checkpoint/pickle.h"

namespace sfvo::checkpoint {

/// The bytes of one storage record (`<archive>/data/<key>` in a torch.save zip).
struct Record {
  std::shared_ptr<const void> data;  ///< keeps the bytes alive while tensors view them
  size_t size = 0;
};

/// Turns the tensors of a parsed pickle into LibTorch tensors over their storage records, fetching
/// each record once. Every view is checked against the record's actual size.
class TensorMaterializer {
 public:
  /// `load(key)` returns the record of storage `key` or throws InputError; `source` names the file.
  TensorMaterializer(std::function<Record(const std::string&)> load, std::string source);

  /// Shapes: the pickled size/stride; dtype from the storage class; CPU; a view of the record (no copy).
  /// Throws InputError when the record is shorter than the storage the pickle declares.
  torch::Tensor tensor(const PickleDocument& document, const PickleValue& value, const std::string& name);

 private:
  std::function<Record(const std::string&)> load_;
  std::string source_;
  std::map<std::string, Record> records_;
};

}  // namespace sfvo::checkpoint
