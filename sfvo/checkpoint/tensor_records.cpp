#include "sfvo/checkpoint/tensor_records.h"

#include "sfvo/core/error.h"

namespace sfvo::checkpoint {

TensorMaterializer::TensorMaterializer(std::function<Record(const std::string&)> load, std::string source)
    : load_(std::move(load)), source_(std::move(source)) {}

torch::Tensor TensorMaterializer::tensor(const PickleDocument& document, const PickleValue& value,
                                         const std::string& name) {
  if (value.kind != PickleValue::Kind::kTensor) {
    throw_input_error(source_, "expected '" + name + "' to be a tensor, got a " + kind_name(value.kind));
  }
  const auto& storage = document.at(value.storage);
  auto found = records_.find(storage.text);
  if (found == records_.end()) found = records_.emplace(storage.text, load_(storage.text)).first;
  const Record& record = found->second;
  const int64_t item_size = static_cast<int64_t>(c10::elementSize(storage.dtype));
  // storage_numel < 2^62 / item_size is implied by the record fitting in memory; check before multiplying.
  if (storage.storage_numel > static_cast<int64_t>(record.size) / item_size) {
    throw_input_error(source_, "expected storage record '" + storage.text + "' of tensor '" + name + "' to hold " +
                                   std::to_string(storage.storage_numel) + " elements of " + std::to_string(item_size) +
                                   " bytes, got " + std::to_string(record.size) + " bytes");
  }
  const auto options = torch::TensorOptions().dtype(storage.dtype).device(torch::kCPU);
  bool empty = false;
  for (int64_t s : value.sizes) empty = empty || s == 0;
  if (empty) return torch::empty(value.sizes, options);
  auto keep = record.data;
  auto* base = static_cast<uint8_t*>(const_cast<void*>(record.data.get())) + value.storage_offset * item_size;
  // The pickle VM checked offset + extent < storage_numel, and storage_numel fits the record.
  if (storage.dtype == torch::kBool) {
    // Bytes other than 0/1 are not valid bools: normalise them instead of trusting the file.
    return torch::from_blob(base, value.sizes, value.strides, [keep](void*) {}, options.dtype(torch::kUInt8)).ne(0);
  }
  return torch::from_blob(base, value.sizes, value.strides, [keep](void*) {}, options);
}

}  // namespace sfvo::checkpoint
