// libFuzzer target for the strict torch.save pickle reader and the tensor views it builds.
// Any input must either parse or raise sfvo::InputError; anything else (a crash, an ASan report,
// another exception) is a bug. See docs/unimatch.md for how to build and run it.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <memory>
#include <string>

#include "sfvo/checkpoint/pickle.h"
#include "sfvo/checkpoint/tensor_records.h"
#include "sfvo/core/error.h"

namespace {

// Records of a size derived from the key, so that both fitting and short records are exercised.
sfvo::checkpoint::Record fake_record(const std::string& key) {
  const size_t size = (std::hash<std::string>{}(key) % 9) * 8;
  auto data = std::shared_ptr<uint8_t>(new uint8_t[size + 1](), std::default_delete<uint8_t[]>());
  return {std::shared_ptr<const void>(data, data.get()), size};
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  sfvo::checkpoint::PickleLimits limits;
  limits.max_values = 1 << 16;  // keep each run small; the limit logic itself is under test too
  limits.max_stack_depth = 1 << 14;
  limits.max_string_bytes = 1 << 16;
  try {
    const auto document = sfvo::checkpoint::parse_pickle(data, size, "fuzz.pkl", limits);
    sfvo::checkpoint::TensorMaterializer materializer(fake_record, "fuzz.pth");
    for (const auto& value : document.values) {
      if (value.kind != sfvo::checkpoint::PickleValue::Kind::kTensor) continue;
      try {
        const auto tensor = materializer.tensor(document, value, "t");
        // Touch every element: an out-of-bounds view would be reported by ASan here.
        volatile double sink = tensor.to(torch::kFloat64).sum().item<double>();
        (void)sink;
      } catch (const sfvo::InputError&) {
      }
    }
  } catch (const sfvo::InputError&) {
  }
  return 0;
}
