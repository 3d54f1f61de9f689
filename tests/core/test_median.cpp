#include "sfvo/core/median.h"

#include <catch2/catch.hpp>

#include <cmath>

TEST_CASE("the median is the middle value, or the mean of the middle two", "[core][median]") {
  CHECK(sfvo::median({3.0, -1.0, 7.0}) == 3.0);
  CHECK(sfvo::median({4.0, 1.0, 10.0, 2.0}) == 3.0);
  CHECK(sfvo::median({5.0}) == 5.0);
  CHECK(sfvo::median({2.0, 2.0, 9.0, 2.0}) == 2.0);
}

TEST_CASE("the median of nothing is NaN", "[core][median]") { CHECK(std::isnan(sfvo::median({}))); }
