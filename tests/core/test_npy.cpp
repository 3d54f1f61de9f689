#include <catch2/catch.hpp>

#include <fstream>

#include "sfvo/core/error.h"
#include "sfvo/core/npy.h"
#include "tests/support.h"

using sfvo::InputError;

TEST_CASE("npy round trip keeps dtype, shape and values", "[core][npy]") {
  const std::string dir = sfvo::test::make_temp_dir("npy");
  for (auto dtype : {torch::kFloat32, torch::kFloat64, torch::kInt64, torch::kUInt8}) {
    torch::manual_seed(1);
    const torch::Tensor original = (torch::rand({2, 3, 5}) * 100).to(dtype);
    sfvo::write_npy(dir + "/a.npy", original);
    const torch::Tensor loaded = sfvo::read_npy(dir + "/a.npy");
    CHECK(loaded.scalar_type() == dtype);
    CHECK(loaded.sizes() == original.sizes());
    CHECK(torch::equal(loaded, original));
  }
}

TEST_CASE("npy reads the official UniMatch fixture arrays", "[core][npy]") {
  const torch::Tensor image = sfvo::read_npy(sfvo::test::shared_path("fixtures/unimatch/flow/image0.npy"));
  CHECK(image.sizes() == torch::IntArrayRef({1, 3, 64, 96}));
  CHECK(image.scalar_type() == torch::kFloat32);
  CHECK(image.min().item<float>() >= 0.0f);
  CHECK(image.max().item<float>() <= 255.0f);
}

TEST_CASE("npy rejects truncated and malformed files with the file name", "[core][npy]") {
  const std::string dir = sfvo::test::make_temp_dir("npy_bad");
  sfvo::write_npy(dir + "/good.npy", torch::ones({4, 4}));
  std::ifstream in(dir + "/good.npy", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Every truncation is an error, never a crash or an over-read.
  for (size_t length = 0; length < bytes.size(); length += 7) {
    CHECK_THROWS_AS(sfvo::parse_npy(bytes.substr(0, length), "cut.npy"), InputError);
  }
  std::string fortran = bytes;
  fortran.replace(fortran.find("False"), 5, "True ");
  CHECK_THROWS_WITH(sfvo::parse_npy(fortran, "f.npy"), Catch::Contains("f.npy") && Catch::Contains("fortran_order"));
  std::string huge = bytes;
  huge.replace(huge.find("(4, 4)"), 6, "(9999999999, 99999)");
  CHECK_THROWS_WITH(sfvo::parse_npy(huge, "h.npy"), Catch::Contains("h.npy"));
  CHECK_THROWS_WITH(sfvo::read_npy(dir + "/missing.npy"), Catch::Contains("missing.npy"));
}
