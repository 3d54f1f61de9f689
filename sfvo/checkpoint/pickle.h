#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <string>
#include <vector>

namespace sfvo::checkpoint {

/// A value of the pickle subset that torch.save writes. Values live in a PickleDocument's arena
/// and refer to each other by index, so hostile memo references (cycles, sharing) cannot leak or
/// recurse.
struct PickleValue {
  enum class Kind { kNone, kBool, kInt, kFloat, kString, kBytes, kTuple, kList, kDict, kGlobal, kStorage, kTensor };

  Kind kind = Kind::kNone;
  bool boolean = false;
  int64_t integer = 0;
  double real = 0.0;
  std::string text;            ///< kString/kBytes content; kGlobal "module.name"; kStorage the record key
  std::vector<size_t> items;   ///< kTuple/kList elements; kDict keys and values interleaved
  // kStorage
  torch::ScalarType dtype = torch::kFloat32;
  int64_t storage_numel = 0;
  // kTensor: a strided view into a storage value
  size_t storage = 0;  ///< index of the kStorage value
  int64_t storage_offset = 0;
  std::vector<int64_t> sizes;
  std::vector<int64_t> strides;
};

/// Human-readable name of a kind ("dict", "tensor", ...), for error messages.
const char* kind_name(PickleValue::Kind kind);

/// The parsed object graph of one pickle.
struct PickleDocument {
  std::vector<PickleValue> values;
  size_t root = 0;

  const PickleValue& at(size_t index) const { return values.at(index); }
  /// The value under string key `key` of dict `dict`, or nullptr.
  const PickleValue* find(const PickleValue& dict, const std::string& key) const;
};

/// Limits that keep a hostile pickle from exhausting memory.
struct PickleLimits {
  size_t max_values = size_t{1} << 24;
  size_t max_stack_depth = size_t{1} << 20;
  size_t max_string_bytes = size_t{1} << 26;
  int64_t max_tensor_dims = 16;
};

/// Runs the strict pickle VM over `bytes` (protocols 2 to 5). Only these globals are accepted:
/// collections.OrderedDict, torch._utils._rebuild_tensor_v2, torch._utils._rebuild_parameter and
/// the typed storage classes torch.{Float,Double,Half,BFloat16,Long,Int,Short,Char,Byte,Bool}Storage;
/// persistent ids must be ('storage', <storage class>, key, location, numel). Nothing is executed.
/// Throws InputError "<source>: ..." for any other global (named), opcode, or malformed,
/// truncated or out-of-range content.
PickleDocument parse_pickle(const uint8_t* bytes, size_t size, const std::string& source,
                            const PickleLimits& limits = {});

}  // namespace sfvo::checkpoint
