#include "tests/support.h"

#include <catch2/catch.hpp>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include <fcntl.h>
#include <unistd.h>

namespace sfvo::test {

std::string shared_path(const std::string& relative) { return std::string(SFVO_SHARED_DIR) + "/" + relative; }

std::string unimatch_fixture(const std::string& task, const std::string& file) {
  return shared_path("fixtures/unimatch/" + task + "/" + file);
}

StderrCapture::StderrCapture(const std::string& path) : path_(path) {
  std::fflush(stderr);
  const int file = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (file < 0) throw std::runtime_error("StderrCapture: cannot create " + path);
  saved_ = ::dup(STDERR_FILENO);
  if (saved_ < 0 || ::dup2(file, STDERR_FILENO) < 0) {
    ::close(file);
    if (saved_ >= 0) ::close(saved_);
    throw std::runtime_error("StderrCapture: cannot redirect stderr to " + path);
  }
  ::close(file);
}

StderrCapture::~StderrCapture() {
  std::fflush(stderr);
  ::dup2(saved_, STDERR_FILENO);
  ::close(saved_);
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string StderrCapture::text() const {
  std::fflush(stderr);
  return read_file(path_);
}

std::string make_temp_dir(const std::string& prefix) {
  static std::atomic<int> counter{0};
  const auto dir = std::filesystem::temp_directory_path() /
                   (prefix + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

bool cuda_or_skip() {
  if (torch::cuda::is_available()) return true;
  WARN("skipped: no CUDA device visible");
  return false;
}

void skip_without_dependency(const std::string& why) {
  const char* strict = std::getenv("SFVO_TESTS_REQUIRE_ALL");
  if (strict != nullptr && std::string(strict) == "1") FAIL("SFVO_TESTS_REQUIRE_ALL=1 but " << why);
  WARN("skipped: " << why);
}

double relative_error(const torch::Tensor& a, const torch::Tensor& b) {
  const auto x = a.to(torch::kCPU, torch::kFloat64), y = b.to(torch::kCPU, torch::kFloat64);
  return ((x - y).abs().max() / y.abs().max().clamp_min(1e-12)).item<double>();
}

double max_abs_diff(const torch::Tensor& a, const torch::Tensor& b) {
  REQUIRE(a.sizes() == b.sizes());
  if (a.numel() == 0) return 0.0;
  return (a.to(torch::kCPU, torch::kFloat64) - b.to(torch::kCPU, torch::kFloat64)).abs().max().item<double>();
}

}  // namespace sfvo::test
