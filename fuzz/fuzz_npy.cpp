// libFuzzer target for the .npy reader (ground-truth depth, saved tensors): any input must parse or
// raise sfvo::InputError; a crash, an ASan report or another exception is a bug. docs/datasets.md
// says how to build and run it.
#include <cstddef>
#include <cstdint>
#include <string>

#include "sfvo/core/error.h"
#include "sfvo/core/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const auto tensor = sfvo::parse_npy(std::string(reinterpret_cast<const char*>(data), size), "fuzz.npy");
    // Touch every element: a view past the buffer would be reported by ASan here.
    volatile double sink = tensor.to(torch::kFloat64).sum().item<double>();
    (void)sink;
  } catch (const sfvo::InputError&) {
  }
  return 0;
}
