#include "tools/bench/operator_count.h"

#include <catch2/catch.hpp>
#include <torch/torch.h>

#include <stdexcept>

using sfvo::bench::count_operators;
using sfvo::bench::launching_operators_so_far;

TEST_CASE("views launch nothing and an elementwise sum launches one kernel", "[bench][operator_count]") {
  const auto a = torch::randn({4, 6}), b = torch::randn({4, 6});
  const auto views = count_operators([&] { (void)a.view({6, 4}).transpose(0, 1).unsqueeze(0); });
  CHECK(views.launching == 0);
  CHECK(views.dispatched >= 3);
  const auto sum = count_operators([&] { (void)(a + b); });
  CHECK(sum.launching == 1);
  CHECK(sum.launching_by_name.at("aten::add") == 1);
}

TEST_CASE("a composite operator counts as the kernels below it", "[bench][operator_count]") {
  const auto a = torch::randn({8, 16}), b = torch::randn({16, 4});
  // matmul of two matrices dispatches mm (its own work) and no kernel of its own.
  const auto product = count_operators([&] { (void)torch::matmul(a, b); });
  CHECK(product.launching_by_name.count("aten::matmul") == 0);
  CHECK(product.launching_by_name.at("aten::mm") == 1);
  CHECK(product.dispatched > product.launching);
  const auto three = count_operators([&] {
    for (int i = 0; i < 3; ++i) (void)torch::matmul(a, b);
  });
  CHECK(three.launching == 3 * product.launching);
}

TEST_CASE("the running count splits work into parts, and counts do not nest", "[bench][operator_count]") {
  const auto a = torch::randn({5}), b = torch::randn({5});
  int64_t after_first = -1;
  const auto count = count_operators([&] {
    (void)(a * b);
    after_first = launching_operators_so_far();
    (void)(a - b);
    (void)(a / b);
    CHECK_THROWS_AS(count_operators([] {}), std::logic_error);
  });
  CHECK(after_first == 1);
  CHECK(count.launching == 3);
  CHECK(launching_operators_so_far() == 0);  // outside a count
  // The callbacks are gone: work after the count is not counted anywhere.
  const auto later = count_operators([&] { (void)(a * b); });
  CHECK(later.launching == 1);
}
