#include <catch2/catch.hpp>

#include <cmath>

#include "sfvo/eval/statistics.h"

TEST_CASE("error statistics follow numpy: population std and the middle mean as median", "[eval][statistics]") {
  const auto stats = sfvo::eval::compute_statistics({4.0, 1.0, 3.0, 2.0});
  CHECK(stats.count == 4);
  CHECK(stats.rmse == Approx(std::sqrt(7.5)));
  CHECK(stats.mean == Approx(2.5));
  CHECK(stats.median == Approx(2.5));
  CHECK(stats.std == Approx(std::sqrt(1.25)));
  CHECK(stats.min == 1.0);
  CHECK(stats.max == 4.0);
  CHECK(sfvo::eval::compute_statistics({5.0, 1.0, 3.0}).median == 3.0);
}

TEST_CASE("statistics of no errors are zeros with count zero", "[eval][statistics]") {
  const auto stats = sfvo::eval::compute_statistics({});
  CHECK(stats.count == 0);
  CHECK(stats.rmse == 0.0);
}
