// libFuzzer target for the zip checksum pass that runs before LibTorch's reader on every checkpoint
// and export: any input must pass or raise sfvo::InputError; a crash, an ASan report, another
// exception or an endless loop is a bug.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "sfvo/core/error.h"
#include "sfvo/core/zip_checksums.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream archive(std::string(reinterpret_cast<const char*>(data), size));
  try {
    sfvo::verify_zip_checksums(archive, "fuzz.pt");
  } catch (const sfvo::InputError&) {
  }
  return 0;
}
