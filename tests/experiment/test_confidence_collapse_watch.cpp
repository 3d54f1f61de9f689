#include <catch2/catch.hpp>

#include <limits>

#include "sfvo/experiment/confidence_collapse_watch.h"

using sfvo::experiment::ConfidenceCollapseWatch;
using sfvo::training::StepRecord;

namespace {

StepRecord record(int64_t step, double fwd_ref_t, double bwd_ref_r = 0.02) {
  StepRecord r;
  r.step = step;
  r.terms = {{"trans", 0.7}, {"conf/fwd/ref_t", fwd_ref_t}, {"conf/fwd/ref_r", 0.03}, {"conf/bwd/ref_r", bwd_ref_r}};
  return r;
}

}  // namespace

TEST_CASE("the collapse watch warns once per term after the patience at the reference term's maximum",
          "[experiment][collapse]") {
  ConfidenceCollapseWatch watch(0.15, 5);
  for (int64_t step = 1; step <= 3; ++step) CHECK(watch.observe(record(step, 0.1500)).empty());
  // A weight lifting off resets the count: 0.1490 is under 0.15·(1 - 1e-3) = 0.14985.
  CHECK(watch.observe(record(4, 0.1490)).empty());
  std::vector<std::string> warnings;
  for (int64_t step = 5; step <= 9; ++step) {
    const auto w = watch.observe(record(step, 0.14999));
    warnings.insert(warnings.end(), w.begin(), w.end());
    CHECK(w.size() == (step == 9 ? 1u : 0u));
  }
  REQUIRE(warnings.size() == 1);
  CHECK_THAT(warnings[0], Catch::Contains("the forward translation weights have collapsed") &&
                              Catch::Contains("conf/fwd/ref_t = 0.14999") && Catch::Contains("for 5 steps since step 5"));
  for (int64_t step = 10; step <= 30; ++step) CHECK(watch.observe(record(step, 0.15)).empty());  // once only
  // Another term collapsing later warns on its own; a skipped (non-finite) record neither counts nor resets.
  ConfidenceCollapseWatch second(0.15, 3);
  CHECK(second.observe(record(1, 0.01, 0.15)).empty());
  CHECK(second.observe(record(2, 0.01, 0.15)).empty());
  StepRecord skipped = record(3, 0.01, std::numeric_limits<double>::quiet_NaN());
  skipped.skipped = true;
  CHECK(second.observe(skipped).empty());
  const auto w = second.observe(record(3, 0.01, 0.15));
  REQUIRE(w.size() == 1);
  CHECK_THAT(w[0], Catch::Contains("the backward rotation weights") && Catch::Contains("since step 1"));
}

TEST_CASE("the collapse watch is off without reference terms (margin 0) and ignores other terms", "[experiment][collapse]") {
  ConfidenceCollapseWatch off(0.0, 1);
  CHECK(off.observe(record(1, 0.0, 0.0)).empty());
  ConfidenceCollapseWatch watch(0.15, 1);
  StepRecord r;
  r.terms = {{"trans", 0.15}, {"conf/fwd/trans", 0.2}, {"corr/flow_fwd", 0.3}};
  CHECK(watch.observe(r).empty());
}
