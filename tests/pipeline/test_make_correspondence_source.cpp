#include <catch2/catch.hpp>

#include <limits>

#include "sfvo/core/error.h"
#include "sfvo/dataset/open_sequence.h"
#include "sfvo/pipeline/make_correspondence_source.h"
#include "tests/pipeline/sequence_fixture.h"

using namespace sfvo;
using namespace sfvo::pipeline;

TEST_CASE("make_correspondence_source builds the named source with the given point budget", "[pipeline]") {
  const auto& data = test::synthetic_kitti(3, 320, 96, 31);
  const auto sequence = dataset::open_sequence("kitti", data.root, "00");
  CorrespondenceSourceSettings settings;
  settings.max_points = 500;
  for (const std::string kind : {"gt", "classic"}) {
    auto source = make_correspondence_source(kind, std::nullopt, settings);
    CHECK(source->name() == kind);
    StageTimings timings;
    const auto pair = source->pair(*sequence, 0, timings);
    INFO(kind << ": " << pair.forward.points.size(1) << " forward, " << pair.backward.points.size(1) << " backward");
    // 320x96 has 30720 pixels, most of them valid: the budget, not the image, sets the count.
    CHECK(pair.forward.points.size(1) == 500);
    CHECK(pair.backward.points.size(1) == 500);
  }
  settings.max_points = 0;
  StageTimings timings;
  const auto all = make_correspondence_source("gt", std::nullopt, settings)->pair(*sequence, 0, timings);
  CHECK(all.forward.points.size(1) > 10000);
}

TEST_CASE("make_correspondence_source refuses unknown kinds, a model kind without a model and misplaced CUDA graphs",
          "[pipeline]") {
  CorrespondenceSourceSettings settings;
  CHECK_THROWS_WITH(make_correspondence_source("sgbm", std::nullopt, settings),
                    Catch::Contains("--correspondence") && Catch::Contains("got sgbm"));
  CHECK_THROWS_WITH(make_correspondence_source("model", std::nullopt, settings), Catch::Contains("--model FILE"));
  settings.cuda_graph = true;
  CHECK_THROWS_WITH(check_correspondence_choice("classic", settings),
                    Catch::Contains("--cuda-graph") && Catch::Contains("--device cpu") && Catch::Contains("classic"));
  CHECK_THROWS_WITH(check_correspondence_choice("model", settings), Catch::Contains("--device cpu"));
  settings.device = torch::Device("cuda");
  CHECK_NOTHROW(check_correspondence_choice("model", settings));
  CHECK_THROWS_AS(check_correspondence_choice("gt", settings), InputError);
}

TEST_CASE("make_correspondence_source refuses the flow check for a source without flow and a negative threshold",
          "[pipeline][flow_consistency]") {
  CorrespondenceSourceSettings settings;
  settings.check_flow_consistency = true;
  CHECK_THROWS_WITH(check_correspondence_choice("classic", settings),
                    Catch::Contains("--flow-consistency") && Catch::Contains("got --correspondence classic"));
  CHECK_NOTHROW(check_correspondence_choice("model", settings));
  settings.flow_consistency.alpha2 = -0.5;
  CHECK_THROWS_WITH(check_correspondence_choice("model", settings),
                    Catch::Contains("--flow-consistency-alpha2") && Catch::Contains("-0.5"));
  settings.flow_consistency.alpha2 = 0.5;
  settings.flow_consistency.alpha1 = std::numeric_limits<double>::infinity();
  CHECK_THROWS_AS(check_correspondence_choice("model", settings), InputError);
}
