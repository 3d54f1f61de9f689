#include <catch2/catch.hpp>

#include <limits>

#include "sfvo/core/error.h"
#include "sfvo/core/finite_check.h"

TEST_CASE("require_finite counts NaN and inf in floating-point tensors of any precision and names them",
          "[core]") {
  auto weights = torch::ones({3, 4});
  CHECK_NOTHROW(sfvo::require_finite("w.pt", "fc.weight", weights));
  weights[0][1] = std::numeric_limits<float>::quiet_NaN();
  weights[2][3] = -std::numeric_limits<float>::infinity();
  CHECK_THROWS_WITH(sfvo::require_finite("w.pt", "fc.weight", weights, "a damaged file?"),
                    Catch::Equals("w.pt: fc.weight: expected finite values, got 2 of 12 NaN or inf (a damaged file?)"));
  // fp16 exports: an inf from a value beyond half's range is caught in the stored precision.
  auto half = torch::full({5}, 70000.0f).to(torch::kHalf);
  CHECK_THROWS_WITH(sfvo::require_finite("m.pt", "head.bias", half),
                    Catch::Equals("m.pt: head.bias: expected finite values, got 5 of 5 NaN or inf"));
  CHECK_THROWS_AS(sfvo::require_finite("m.pt", "x", weights.to(torch::kFloat64)), sfvo::InputError);
  // Integer buffers (step counters, indices) and undefined tensors are not weights.
  CHECK_NOTHROW(sfvo::require_finite("m.pt", "steps", torch::full({2}, 7, torch::kLong)));
  CHECK_NOTHROW(sfvo::require_finite("m.pt", "none", torch::Tensor()));
}
