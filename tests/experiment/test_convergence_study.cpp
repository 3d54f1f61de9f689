// The solver-iteration study behind sfvo_convergence: where a curve settles, and that the solver
// converges on the reduced ground truth of a static synthetic sequence from both starts.
#include <catch2/catch.hpp>

#include <stdexcept>

#include "sfvo/core/error.h"
#include "sfvo/dataset/open_sequence.h"
#include "sfvo/experiment/checkpoint_on_sequence.h"
#include "sfvo/experiment/convergence_study.h"
#include "tests/dataset/synth_fixture.h"

using namespace sfvo;

TEST_CASE("a curve settles at the first iteration after which it stays within 5 % of its last value",
          "[experiment][convergence]") {
  CHECK(experiment::settles_at({5.0, 3.0, 1.04, 0.97, 1.01, 1.0}) == 3);
  CHECK(experiment::settles_at({5.0, 3.0, 1.06, 0.97, 1.01, 1.0}) == 4);
  CHECK(experiment::settles_at({2.0}) == 1);
  CHECK(experiment::settles_at({1.0, 10.0}) == 2);
  // Below 2e-3 the band is the absolute 1e-4: 5 % of 1e-5 would never be met by rounding noise.
  CHECK(experiment::settles_at({1e-3, 1.5e-4, 9e-5, 1e-5}) == 3);
  CHECK_THROWS_AS(experiment::settles_at({}), std::invalid_argument);
}

TEST_CASE("on the reduced ground truth of a static sequence the solver converges from both starts",
          "[experiment][convergence]") {
  // The shipped model's weights: the alternation converges only under weights that favour far
  // points for rotation and near ones for translation (docs/solver.md), which a random head lacks.
  const auto opened = experiment::open_checkpoint_on_sequence(SFVO_SHIPPED_MODEL, "kitti-color",
                                                              sfvo::test::tiny_kitti().root, "00",
                                                              /*dense_ground_truth=*/true);
  REQUIRE(opened.pairs->size() == 5);
  const auto study = experiment::study_convergence(opened.network, *opened.pairs, 0, 12,
                                                   experiment::OracleFields::kBoth, opened.sequence->name());
  CHECK(study.pairs == 4);  // the oracle needs the next pair's disparity
  REQUIRE(study.from_identity.translation_m.size() == 12);
  REQUIRE(study.warm_started.rotation_deg.size() == 12);
  CAPTURE(study.from_identity.translation_m, study.from_identity.rotation_deg, study.warm_started.translation_m,
          study.warm_started.rotation_deg);
  // Measured: 4.4 cm and 0.57 deg after one iteration from the identity, 1.3 mm and 0.005 deg at
  // K = 12 from either start; the warm start begins at 0.9 mm.
  CHECK(study.from_identity.translation_m.front() > 0.02);
  CHECK(study.from_identity.translation_m.back() < 0.005);
  CHECK(study.from_identity.rotation_deg.back() < 0.02);
  CHECK(study.warm_started.translation_m.front() < study.from_identity.translation_m.front() / 10);
  CHECK(study.warm_started.translation_m.back() < 0.005);
  CHECK(study.warm_started.rotation_deg.back() < 0.02);
  CHECK(experiment::settles_at(study.warm_started.translation_m) <= experiment::settles_at(study.from_identity.translation_m));

  const auto& pairs = *opened.pairs;
  CHECK_THROWS_WITH(experiment::study_convergence(opened.network, pairs, 1, 12, std::nullopt, "kitti/00"),
                    Catch::Contains("kitti/00: expected at least 2 frame pairs"));
  CHECK_THROWS_WITH(experiment::study_convergence(opened.network, pairs, 0, 0, std::nullopt, "kitti/00"),
                    Catch::Contains("expected 1..1000 solver iterations, got 0"));
}
