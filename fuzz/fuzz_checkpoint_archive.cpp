// libFuzzer target for whole torch.save archives held in memory: the zip container (LibTorch's
// PyTorchStreamReader, uninstrumented) and then the strict pickle reader and tensor views.
// Success or sfvo::InputError are the only acceptable outcomes. SFVO's own TorchScript-based
// archives (with constants.pkl) are trusted input and skipped here.
#include <cstddef>
#include <cstdint>
#include <string>

#include "sfvo/checkpoint/state_dict.h"
#include "sfvo/core/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  if (bytes.find("constants.pkl") != std::string::npos) return 0;
  try {
    const auto state = sfvo::checkpoint::load_state_dict_from_memory(bytes, "fuzz.pth");
    double sum = 0;
    for (const auto& entry : state.entries) sum += entry.second.to(torch::kFloat64).sum().item<double>();
    volatile double sink = sum;
    (void)sink;
  } catch (const sfvo::InputError&) {
  }
  return 0;
}
