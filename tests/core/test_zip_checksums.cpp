#include <catch2/catch.hpp>

#include <torch/torch.h>

#include <cstdint>
#include <fstream>
#include <sstream>

#include "sfvo/core/error.h"
#include "sfvo/core/zip_checksums.h"
#include "tests/support.h"

namespace {

// An archive as LibTorch writes checkpoints (stored entries, a zip64 end record beside the plain one).
std::string saved_archive() {
  torch::manual_seed(5);
  std::ostringstream out;
  torch::save(torch::randn({64, 8}), out);
  return out.str();
}

void check(const std::string& bytes) {
  std::istringstream in(bytes);
  sfvo::verify_zip_checksums(in, "archive.pt");
}

size_t end_record(const std::string& bytes) { return bytes.rfind(std::string("PK\x05\x06", 4)); }

}  // namespace

TEST_CASE("zip checksums pass LibTorch's own archive and a file that is not a zip", "[core][zip]") {
  const auto bytes = saved_archive();
  REQUIRE(bytes.size() > 2048);
  CHECK_NOTHROW(check(bytes));
  CHECK_NOTHROW(check("not a zip archive at all"));
  CHECK_NOTHROW(check(""));
  // The end record's central-directory offset set to 0xFFFFFFFF sends the reader to the zip64 record.
  auto zip64 = bytes;
  const size_t end = end_record(zip64);
  REQUIRE(end != std::string::npos);
  for (int i = 0; i < 4; ++i) zip64[end + 16 + i] = static_cast<char>(0xFF);
  CHECK_NOTHROW(check(zip64));
  // A file on disk, and a path that cannot be opened (left to the caller's reader).
  const std::string path = sfvo::test::make_temp_dir("zip_checksums") + "/saved.pt";
  std::ofstream(path, std::ios::binary) << bytes;
  CHECK_NOTHROW(sfvo::verify_zip_file_checksums(path));
  CHECK_NOTHROW(sfvo::verify_zip_file_checksums(path + ".missing"));
}

TEST_CASE("a changed byte in a stored entry is refused with the entry's name", "[core][zip]") {
  const auto bytes = saved_archive();
  // The tensor's 2 KB of float data are most of the file: its middle byte is one of them.
  std::string changed = bytes;
  changed[bytes.size() / 2] = static_cast<char>(changed[bytes.size() / 2] ^ 0x40);
  try {
    check(changed);
    FAIL("a damaged archive passed");
  } catch (const sfvo::InputError& error) {
    const std::string what = error.what();
    CHECK_THAT(what, Catch::StartsWith("archive.pt: ") && Catch::Contains("/data/0: expected CRC-32 ") &&
                         Catch::Contains("a damaged file"));
  }
}

TEST_CASE("a central directory outside the file is refused, not read", "[core][zip]") {
  auto bytes = saved_archive();
  const size_t end = end_record(bytes);
  REQUIRE(end != std::string::npos);
  // Offset 0x7FFFFFF0: far past the end of a file of a few KB.
  const unsigned char offset[4] = {0xF0, 0xFF, 0xFF, 0x7F};
  for (int i = 0; i < 4; ++i) bytes[end + 16 + i] = static_cast<char>(offset[i]);
  CHECK_THROWS_AS(check(bytes), sfvo::InputError);
  CHECK_THROWS_WITH(check(bytes), Catch::Contains("central directory: expected it inside the file"));
  // A truncated zip64 record: the locator points past the end.
  auto truncated = saved_archive();
  const size_t end2 = end_record(truncated);
  for (int i = 0; i < 4; ++i) truncated[end2 + 16 + i] = static_cast<char>(0xFF);
  const size_t locator = end2 - 20;
  for (int i = 0; i < 8; ++i) truncated[locator + 8 + i] = static_cast<char>(i < 4 ? 0xFF : 0x00);
  CHECK_THROWS_WITH(check(truncated), Catch::Contains("zip64 end record: expected it inside the file"));
}
