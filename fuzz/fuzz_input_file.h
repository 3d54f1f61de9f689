#pragma once
// For fuzz targets whose readers take a path: the input is written to a file first.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace sfvo::fuzz {

/// Writes `bytes` to `name` in a folder of this process's own, in memory-backed /dev/shm where it
/// exists (every run writes a file), and returns the path. The folder goes when the process exits.
inline std::string write_input_file(const std::string& name, const std::string& bytes) {
  namespace fs = std::filesystem;
  // Removed when the process exits: fork mode starts many processes.
  struct Folder {
    fs::path path;
    Folder() {
      const fs::path base = fs::exists("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
      path = base / ("sfvo_fuzz_" + std::to_string(getpid()));
      fs::create_directories(path);
    }
    ~Folder() {
      std::error_code ignored;
      fs::remove_all(path, ignored);
    }
  };
  static const Folder dir;
  const auto path = (dir.path / name).string();
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

}  // namespace sfvo::fuzz
