#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "sfvo/core/atomic_file.h"
#include "tests/support.h"

TEST_CASE("an interrupted atomic write leaves the previous file intact", "[core][atomic]") {
  const std::string dir = sfvo::test::make_temp_dir("atomic");
  const std::string path = dir + "/file.txt";
  sfvo::write_file_atomically(path, [](std::ostream& out) { out << "first"; });
  CHECK_THROWS(sfvo::write_file_atomically(path, [](std::ostream& out) {
    out << "partial";
    throw std::runtime_error("writer failed half way");
  }));
  std::ifstream in(path);
  std::string content;
  in >> content;
  CHECK(content == "first");
  // No temporary is left behind.
  int entries = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) entries += entry.is_regular_file();
  CHECK(entries == 1);
}
