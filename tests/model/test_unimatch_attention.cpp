// The window bookkeeping (partition, shift, seam mask) checked against a brute-force definition of
// shifted-window attention, on grids of sizes other than the fixtures'.
#include <catch2/catch.hpp>

#include <cmath>

#include "sfvo/model/unimatch/attention.h"
#include "sfvo/model/unimatch/position.h"
#include "tests/support.h"

namespace {

using sfvo::unimatch::WindowLayout;

// Swin attention by definition: token p attends to token q iff both fall in the same window of
// the cyclically shifted grid; pairs from different regions of the pre-shift grid get -100.
torch::Tensor brute_force_window_attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                                           int64_t h, int64_t w, int64_t splits, bool shifted) {
  const int64_t wh = h / splits, ww = w / splits, sh = shifted ? wh / 2 : 0, sw = shifted ? ww / 2 : 0;
  auto window_of = [&](int64_t y, int64_t x) {
    const int64_t ys = ((y - sh) % h + h) % h, xs = ((x - sw) % w + w) % w;  // position after roll(-s)
    return (ys / wh) * splits + xs / ww;
  };
  auto region = [&](int64_t y, int64_t x) {  // label in the rolled frame, as upstream's mask
    const int64_t ys = ((y - sh) % h + h) % h, xs = ((x - sw) % w + w) % w;
    const int64_t ry = ys < h - wh ? 0 : (ys < h - sh ? 1 : 2);
    const int64_t rx = xs < w - ww ? 0 : (xs < w - sw ? 1 : 2);
    return ry * 3 + rx;
  };
  const int64_t c = q.size(2);
  auto out = torch::zeros_like(q);
  for (int64_t p = 0; p < h * w; ++p) {
    std::vector<int64_t> keys;
    std::vector<double> bias;
    for (int64_t r = 0; r < h * w; ++r) {
      if (window_of(p / w, p % w) != window_of(r / w, r % w)) continue;
      keys.push_back(r);
      bias.push_back(shifted && region(p / w, p % w) != region(r / w, r % w) ? -100.0 : 0.0);
    }
    const auto idx = torch::tensor(keys);
    const auto scores = (k[0].index_select(0, idx).matmul(q[0][p]) / std::sqrt(double(c))) + torch::tensor(bias, q.options());
    out[0][p] = torch::softmax(scores, 0).matmul(v[0].index_select(0, idx));
  }
  return out;
}

}  // namespace

TEST_CASE("split-window attention matches its brute-force definition on non-square grids", "[model][attention]") {
  torch::manual_seed(0);
  for (auto [h, w, splits] : std::vector<std::tuple<int64_t, int64_t, int64_t>>{{8, 12, 2}, {6, 10, 2}, {12, 6, 3}}) {
    for (bool shifted : {false, true}) {
      CAPTURE(h, w, splits, shifted);
      const auto q = torch::randn({1, h * w, 8}, torch::kFloat64);
      const auto k = torch::randn({1, h * w, 8}, torch::kFloat64);
      const auto v = torch::randn({1, h * w, 8}, torch::kFloat64);
      const WindowLayout layout{h, w, splits, shifted};
      const auto mask = shifted ? sfvo::unimatch::shifted_window_mask(layout, torch::kCPU).to(torch::kFloat64) : torch::Tensor();
      const auto windows = sfvo::unimatch::single_head_attention(layout.partition(q), layout.partition(k),
                                                                         layout.partition(v), mask);
      const auto ours = layout.merge(windows);
      CHECK(sfvo::test::max_abs_diff(ours, brute_force_window_attention(q, k, v, h, w, splits, shifted)) < 1e-10);
    }
  }
}

TEST_CASE("window partition and merge are inverse for shifted and plain layouts", "[model][attention]") {
  const auto x = torch::arange(2 * 8 * 12 * 3, torch::kFloat32).view({2, 96, 3});
  for (bool shifted : {false, true}) {
    const WindowLayout layout{8, 12, 2, shifted};
    CHECK(torch::equal(layout.merge(layout.partition(x)), x));
  }
}

TEST_CASE("the windowed position encoding repeats one window's sine encoding", "[model][position]") {
  const auto pos = sfvo::unimatch::windowed_position_encoding(128, 8, 12, 2, torch::kCPU);  // [128, 8, 12]
  REQUIRE(pos.sizes() == torch::IntArrayRef({128, 8, 12}));
  using torch::indexing::Slice;
  CHECK(torch::equal(pos.index({Slice(), Slice(0, 4), Slice(0, 6)}), pos.index({Slice(), Slice(4, 8), Slice(6, 12)})));
  // Channel 0 is sin(y_embed), y_embed = (y + 1) / 4 * 2 pi in a 4-row window; channel 64 is sin(x_embed).
  CHECK(pos[0][1][0].item<float>() == Approx(std::sin(2.0 / 4 * 2 * M_PI)).margin(1e-5));
  CHECK(pos[1][1][0].item<float>() == Approx(std::cos(2.0 / 4 * 2 * M_PI)).margin(1e-5));
  CHECK(pos[64][0][2].item<float>() == Approx(std::sin(3.0 / 6 * 2 * M_PI)).margin(1e-5));
}

TEST_CASE("blockwise attention equals the whole-matrix attention, masked and not", "[model][attention]") {
  torch::manual_seed(3);
  const WindowLayout layout{6, 10, 2, true};  // 4 windows of 15 tokens
  const auto mask = sfvo::unimatch::shifted_window_mask(layout, torch::kCPU).to(torch::kFloat64);
  const auto q = torch::randn({8, 15, 8}, torch::kFloat64);  // 2 images x 4 windows
  const auto k = torch::randn({8, 15, 8}, torch::kFloat64);
  const auto v = torch::randn({8, 15, 8}, torch::kFloat64);
  torch::Tensor whole_masked, whole_plain;
  {
    // With a gradient the whole matrix is used: the reference here.
    const auto qg = q.clone().requires_grad_(true);
    whole_masked = sfvo::unimatch::single_head_attention(qg, k, v, mask).detach();
    whole_plain = sfvo::unimatch::single_head_attention(qg, k, v).detach();
  }
  const int64_t row_bytes = 8 * 15 * 8;  // N * Lk * sizeof(double)
  for (int64_t rows : {1, 4, 7, 15, 40}) {  // 4 and 7 leave a short last block
    CAPTURE(rows);
    const auto masked = sfvo::unimatch::blockwise_attention(q, k, v, mask, rows * row_bytes);
    const auto plain = sfvo::unimatch::blockwise_attention(q, k, v, {}, rows * row_bytes);
    REQUIRE(masked.sizes() == whole_masked.sizes());
    CHECK(sfvo::test::max_abs_diff(masked, whole_masked) < 1e-12);
    CHECK(sfvo::test::max_abs_diff(plain, whole_plain) < 1e-12);
  }
  // The mask matters here, so a block that took the wrong mask rows would show.
  CHECK(sfvo::test::max_abs_diff(whole_masked, whole_plain) > 1e-3);
}

TEST_CASE("attention without a gradient (blockwise on the CPU) matches the attention with one", "[model][attention]") {
  torch::manual_seed(4);
  // 4 x 3000 x 3000 float32 scores = 144 MB, above the inference block size.
  const auto q = torch::randn({4, 3000, 16});
  const auto k = torch::randn({4, 3000, 16});
  const auto v = torch::randn({4, 3000, 16});
  REQUIRE(int64_t{4} * 3000 * 3000 * 4 > sfvo::unimatch::inference_score_block_bytes());
  const auto with_grad = sfvo::unimatch::single_head_attention(q.clone().requires_grad_(true), k, v).detach();
  torch::NoGradGuard no_grad;
  CHECK(sfvo::test::max_abs_diff(sfvo::unimatch::single_head_attention(q, k, v), with_grad) < 1e-5);
}
