#pragma once

#include <torch/torch.h>

#include <string>

namespace sfvo::test {

/// Path of a file under the shared fixtures folder (../shared beside the checkout).
std::string shared_path(const std::string& relative);

/// A fresh empty directory under the system temp dir, unique per call.
std::string make_temp_dir(const std::string& prefix);

/// The whole file, byte for byte (empty when it cannot be opened).
std::string read_file(const std::string& path);

/// True when CUDA tests can run; otherwise logs why they are skipped.
bool cuda_or_skip();

/// For a test whose optional dependency (Gloo, python3-torch) this build lacks: a warning, so that
/// other builds (the GPU machine's) still pass; but a failure under SFVO_TESTS_REQUIRE_ALL=1, which
/// tools/test.sh sets because tools/install_deps.sh installs them all and a skip there hides breakage.
/// The caller returns after it.
void skip_without_dependency(const std::string& why);

/// float64 on the CPU, the precision of reference computations.
inline const torch::TensorOptions kF64 = torch::TensorOptions().dtype(torch::kFloat64);

/// Path of a file of the official UniMatch fixtures: fixtures/unimatch/<task>/<file>.
std::string unimatch_fixture(const std::string& task, const std::string& file);

/// Sends this process's stderr (file descriptor 2) to a file for the object's lifetime, and back
/// on destruction, also when a test throws. Throws std::runtime_error if the file cannot be made.
class StderrCapture {
 public:
  explicit StderrCapture(const std::string& path);
  ~StderrCapture();
  StderrCapture(const StderrCapture&) = delete;
  StderrCapture& operator=(const StderrCapture&) = delete;
  /// What was written to stderr so far.
  std::string text() const;

 private:
  std::string path_;
  int saved_ = -1;
};

/// How far a faithful float32 CPU implementation may be from the official UniMatch fixtures at 1/8
/// resolution, in 1/8 pixels (matching and propagation). The fixtures' README finds outputs moving
/// by 5e-3 px when an input is scaled by 1 + 1e-5, so the BLAS's summation order alone shows: on a
/// 2-core AMD EPYC (AVX2, OpenBLAS 0.3.21) the flow was 9.4e-4 off after matching and 1.06e-3
/// after propagation, under 1e-3 on earlier machines. A wrong layer is off by tenths of a pixel.
constexpr double kUniMatchEighthTolerance = 2e-3;

/// Largest absolute difference between two tensors of the same shape (as double).
double max_abs_diff(const torch::Tensor& a, const torch::Tensor& b);

/// Largest absolute difference over the largest magnitude of `b` (as double).
double relative_error(const torch::Tensor& a, const torch::Tensor& b);

}  // namespace sfvo::test
