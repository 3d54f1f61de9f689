#include <catch2/catch.hpp>

#include <limits>

#include "sfvo/geometry/flow_consistency.h"

using namespace sfvo;

namespace {

constexpr int64_t kRows = 12, kCols = 20;
const auto kDouble = torch::dtype(torch::kFloat64);

// A field [1, 2, H, W] of one vector (u, v) at every pixel.
torch::Tensor constant_flow(double u, double v) {
  return torch::stack({torch::full({kRows, kCols}, u, kDouble), torch::full({kRows, kCols}, v, kDouble)}).unsqueeze(0);
}

// Where p + (u, v) stays within [-0.5, W-0.5] x [-0.5, H-0.5], [H, W] bool.
torch::Tensor ends_inside(double u, double v) {
  const auto x = torch::arange(kCols, kDouble).view({1, kCols}).expand({kRows, kCols}) + u;
  const auto y = torch::arange(kRows, kDouble).view({kRows, 1}).expand({kRows, kCols}) + v;
  return (x >= -0.5) & (x <= kCols - 0.5) & (y >= -0.5) & (y <= kRows - 0.5);
}

}  // namespace

TEST_CASE("opposite constant flows are consistent wherever their ends stay in the image", "[geometry][flow_consistency]") {
  const auto c = flow_consistency(constant_flow(2, 1), constant_flow(-2, -1), {});
  REQUIRE(c.forward.sizes() == torch::IntArrayRef({1, 1, kRows, kCols}));
  REQUIRE(c.forward.scalar_type() == torch::kBool);
  CHECK(c.forward[0][0].equal(ends_inside(2, 1)));
  CHECK(c.backward[0][0].equal(ends_inside(-2, -1)));
  // The last two columns and the last row leave the image forward: (W-2)·(H-1) of H·W stay.
  CHECK(c.forward_share.item<double>() == Approx(static_cast<double>((kCols - 2) * (kRows - 1)) / (kRows * kCols)));
  CHECK(c.backward_share.item<double>() == Approx(static_cast<double>((kCols - 2) * (kRows - 1)) / (kRows * kCols)));
}

TEST_CASE("a backward field off by (3, 2) px in a patch marks exactly that patch's preimage in the forward mask",
          "[geometry][flow_consistency]") {
  // Forward (+3, +2); the backward field is (-3, -2) except rows 6-8, columns 10-13 of frame t+1,
  // which are zero, (3, 2) off. Forward pixels that land there are rows 4-6, columns 7-10 of frame t.
  auto backward = constant_flow(-3, -2);
  backward.index_put_({0, 0, torch::indexing::Slice(6, 9), torch::indexing::Slice(10, 14)}, 0.0);
  const auto c = flow_consistency(constant_flow(3, 2), backward, {});
  auto expected = ends_inside(3, 2).clone();
  expected.index_put_({torch::indexing::Slice(4, 7), torch::indexing::Slice(7, 11)}, false);
  CHECK(c.forward[0][0].equal(expected));
  // Backward: the patch's own pixels are the inconsistent ones (their ends, forward, are fine).
  auto expected_bw = ends_inside(-3, -2).clone();
  expected_bw.index_put_({torch::indexing::Slice(6, 9), torch::indexing::Slice(10, 14)}, false);
  CHECK(c.backward[0][0].equal(expected_bw));
}

TEST_CASE("the backward flow is sampled at the forward flow's end, with x in channel 0", "[geometry][flow_consistency]") {
  // Forward (+4, +1) everywhere. The backward field is consistent, (-4, -1), only in column 14 of
  // frame t+1 and (+4, +1) elsewhere: so only forward pixels of column 10 (10 + 4) are consistent.
  // Sampling b at p instead would pass column 14 of frame t; swapped channels would pass column
  // 13 (13 + 1).
  auto backward = constant_flow(4, 1);
  backward.index_put_({0, 0, torch::indexing::Slice(), 14}, -4.0);
  backward.index_put_({0, 1, torch::indexing::Slice(), 14}, -1.0);
  const auto c = flow_consistency(constant_flow(4, 1), backward, {});
  auto expected = torch::zeros({kRows, kCols}, torch::kBool);
  expected.index_put_({torch::indexing::Slice(0, kRows - 1), 10}, true);  // the last row ends below the image
  CHECK(c.forward[0][0].equal(expected));
}

TEST_CASE("the backward flow is interpolated between pixels at a fractional end", "[geometry][flow_consistency]") {
  // Backward flow u = 1 - x/2 varies along x; the forward flow (1.5, 0) ends half-way between
  // pixels, where bilinear sampling gives b = 1 - (x + 1.5)/2. The nearest pixel's vector would be
  // 0.25 off, b at p itself 0.75 off: either moves the cancelling pixels out of the tight threshold.
  const auto x = torch::arange(kCols, kDouble).view({1, kCols}).expand({kRows, kCols});
  const auto backward = torch::stack({-x / 2.0 + 1.0, torch::zeros({kRows, kCols}, kDouble)}).unsqueeze(0);
  // f + b(p + f) = 1.5 - (x + 1.5)/2 + 1 = 1.75 - x/2: zero at x = 3.5, |.| < 0.3 for x in (2.9, 4.1).
  FlowConsistencyOptions tight;
  tight.alpha1 = 0;
  tight.alpha2 = 0.3 * 0.3;
  const auto c = flow_consistency(constant_flow(1.5, 0), backward, tight);
  auto expected = torch::zeros({kRows, kCols}, torch::kBool);
  expected.index_put_({torch::indexing::Slice(), torch::indexing::Slice(3, 5)}, true);  // x = 3, 4
  CHECK(c.forward[0][0].equal(expected));
}

TEST_CASE("a non-finite flow vector is inconsistent and no NaN reaches the outputs", "[geometry][flow_consistency]") {
  auto forward = constant_flow(1, 0), backward = constant_flow(-1, 0);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  forward.index_put_({0, 0, 3, 4}, nan);
  forward.index_put_({0, 1, 5, 6}, inf);
  backward.index_put_({0, 1, 8, 12}, nan);
  // A zero forward vector on the broken backward one: a NaN read as zero would cancel it.
  forward.index_put_({0, torch::indexing::Slice(), 8, 12}, 0.0);
  const auto c = flow_consistency(forward, backward, {});
  CHECK_FALSE(c.forward[0][0][3][4].item<bool>());
  CHECK_FALSE(c.forward[0][0][5][6].item<bool>());
  CHECK_FALSE(c.backward[0][0][8][12].item<bool>());
  // The forward pixel that ends on the broken backward vector, (8, 11), is inconsistent too; its
  // neighbours that end elsewhere are not.
  CHECK_FALSE(c.forward[0][0][8][11].item<bool>());
  CHECK(c.forward[0][0][8][10].item<bool>());
  CHECK(c.forward[0][0][7][11].item<bool>());
  CHECK_FALSE(c.forward[0][0][8][12].item<bool>());
  CHECK(std::isfinite(c.forward_share.item<double>()));
  CHECK(std::isfinite(c.backward_share.item<double>()));
  CHECK(c.forward.sum().item<int64_t>() == ends_inside(1, 0).sum().item<int64_t>() - 4);
}

TEST_CASE("flow consistency options name the field and the rule they violate", "[geometry][flow_consistency]") {
  FlowConsistencyOptions options;
  CHECK_NOTHROW(options.validate());
  options.alpha1 = -0.1;
  options.alpha2 = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(options.validate(), Catch::Contains("alpha1 = -0.1 violates finite and >= 0") &&
                                            Catch::Contains("alpha2 = nan violates finite and >= 0"));
  CHECK_THROWS_AS(flow_consistency(constant_flow(0, 0), constant_flow(0, 0), options), std::invalid_argument);
  CHECK_THROWS_WITH(flow_consistency(constant_flow(0, 0), torch::zeros({1, 2, kRows, kCols + 1}, kDouble), {}),
                    Catch::Contains("flow_bw"));
}
