#include <catch2/catch.hpp>

#include <utility>
#include <vector>

#include "sfvo/dataset/open_sequence.h"
#include "sfvo/pipeline/network_correspondences.h"
#include "tests/pipeline/sequence_fixture.h"

using namespace sfvo;
using namespace sfvo::pipeline;

namespace {

// A network that records what it is given and answers with constant fields of the right shapes
// (disparity 4 and no flow at 1/8: every pixel a valid correspondence).
class RecordingNetwork : public CorrespondenceNetwork {
 public:
  std::vector<torch::Tensor> stereo_lefts, stereo_rights, pair_left_t, pair_left_t1, pair_right_t;

  StereoState stereo(const torch::Tensor& left, const torch::Tensor& right) override {
    stereo_lefts.push_back(left);
    stereo_rights.push_back(right);
    const int64_t h = left.size(2) / 8, w = left.size(3) / 8;
    return {torch::full({1, 1, h, w}, 4.0), torch::zeros({1, 8, h, w}), torch::Tensor()};
  }

  NetworkFields pair(const NetworkInputs& in, const StereoState& t, const StereoState& t1) override {
    pair_left_t.push_back(in.left_t);
    pair_left_t1.push_back(in.left_t1);
    pair_right_t.push_back(in.right_t);
    const int64_t h = t.disparity.size(2), w = t.disparity.size(3);
    NetworkFields f;
    f.disparity_t = t.disparity;
    f.disparity_t1 = t1.disparity;
    f.flow_forward = torch::zeros({1, 2, h, w});
    f.flow_backward = torch::zeros({1, 2, h, w});
    f.intrinsics = in.intrinsics / 8.0;
    for (auto* map : {&f.rotation_forward, &f.translation_forward, &f.rotation_backward, &f.translation_backward})
      *map = torch::full({1, 1, h, w}, 0.5);
    return f;
  }
};

}  // namespace

TEST_CASE("model correspondences run each frame's stereo and image preparation once over a sequence",
          "[pipeline][model]") {
  const auto& data = test::synthetic_kitti(4, 128, 64, 71);
  const auto sequence = dataset::open_sequence("kitti", data.root, "00");
  auto network = std::make_shared<RecordingNetwork>();
  NetworkCorrespondences source(network, {});
  StageTimings timings;
  for (size_t i = 0; i + 1 < sequence->size(); ++i) {
    const auto pair = source.pair(*sequence, i, timings);
    CHECK(pair.forward.points.size(1) == 8 * 16);  // every 1/8 pixel of the 64x128 frame
  }
  // Frames 0, 1, 2, 3: four stereo runs for three pairs, not six.
  REQUIRE(network->stereo_lefts.size() == 4);
  REQUIRE(network->pair_left_t.size() == 3);
  for (size_t k = 1; k < 3; ++k) {
    CAPTURE(k);
    // Pair k's frame t is pair k-1's frame t+1: the same prepared image, not a second one.
    CHECK(network->pair_left_t[k].is_same(network->pair_left_t1[k - 1]));
    CHECK_FALSE(network->pair_right_t[k].defined());  // its stereo was kept
  }
  CHECK(network->pair_right_t[0].defined());
  // The kept image is the frame's own: the same values as preparing it afresh.
  auto fresh_network = std::make_shared<RecordingNetwork>();
  NetworkCorrespondences again(fresh_network, {});
  (void)again.pair(*sequence, 2, timings);
  CHECK(fresh_network->pair_left_t[0].equal(network->pair_left_t[2]));
  // Asked out of order, it prepares both frames again.
  (void)source.pair(*sequence, 0, timings);
  CHECK(network->pair_right_t.back().defined());
  CHECK(network->stereo_lefts.size() == 6);
}

namespace {

// A network that solves the pose itself (as an exported one does) and whose flows cancel except in
// one patch of frame t+1, rows 2-4 and columns 5-9 of its 8x16 grid, where the backward flow is
// (3, 0) against a zero forward flow. The forward flow of the patch's pixels ends on them too, so
// both directions fail the check there: 15 of 128 pixels.
class PatchedFlowNetwork : public CorrespondenceNetwork {
 public:
  bool patch = true;

  StereoState stereo(const torch::Tensor& left, const torch::Tensor&) override {
    return {torch::full({1, 1, left.size(2) / 8, left.size(3) / 8}, 4.0), torch::Tensor(), torch::Tensor()};
  }

  NetworkFields pair(const NetworkInputs& in, const StereoState& t, const StereoState& t1) override {
    const int64_t h = t.disparity.size(2), w = t.disparity.size(3);
    NetworkFields f;
    f.disparity_t = t.disparity;
    f.disparity_t1 = t1.disparity;
    f.flow_forward = torch::zeros({1, 2, h, w});
    f.flow_backward = torch::zeros({1, 2, h, w});
    if (patch) f.flow_backward.index_put_({0, 0, torch::indexing::Slice(2, 5), torch::indexing::Slice(5, 10)}, 3.0);
    f.intrinsics = in.intrinsics / 8.0;
    f.rotation_forward = torch::full({1, 1, h, w}, 0.5);
    f.translation_forward = torch::full({1, 1, h, w}, 0.25);
    f.rotation_backward = torch::full({1, 1, h, w}, 0.5);
    f.translation_backward = torch::full({1, 1, h, w}, 0.25);
    f.R_next_cur = torch::eye(3).unsqueeze(0);
    f.t_next_cur = torch::tensor({{0.0, 0.0, 0.1}});
    f.pose_valid = torch::ones({1}, torch::kBool);
    return f;
  }
};

// Row-major indices of the 8x16 grid outside the patch.
torch::Tensor indices_outside_patch() {
  std::vector<int64_t> indices;
  for (int64_t r = 0; r < 8; ++r)
    for (int64_t c = 0; c < 16; ++c)
      if (r < 2 || r >= 5 || c < 5 || c >= 10) indices.push_back(r * 16 + c);
  return torch::tensor(indices);
}

FramePair patched_pair(bool patch, bool check) {
  const auto& data = test::synthetic_kitti(3, 128, 64, 71);
  const auto sequence = dataset::open_sequence("kitti", data.root, "00");
  auto network = std::make_shared<PatchedFlowNetwork>();
  network->patch = patch;
  NetworkCorrespondencesOptions options;
  options.check_flow_consistency = check;
  NetworkCorrespondences source(network, options);
  StageTimings timings;
  return source.pair(*sequence, 0, timings);
}

}  // namespace

TEST_CASE("the flow check zeroes both weights where the flows disagree and drops the model's own solve",
          "[pipeline][model][flow_consistency]") {
  const auto pair = patched_pair(true, true), unchecked = patched_pair(true, false);
  // compact_direction keeps pixels of nonzero weight only: the patch's are gone, the rest are
  // those of the unchecked pair, with their weights.
  const auto outside = indices_outside_patch();
  for (const auto& [c, all] : {std::pair{&pair.forward, &unchecked.forward}, std::pair{&pair.backward, &unchecked.backward}}) {
    REQUIRE(all->points.size(1) == 128);
    REQUIRE(c->points.size(1) == 128 - 15);
    CHECK(c->points.equal(all->points.index_select(1, outside)));
    CHECK(c->bearings.equal(all->bearings.index_select(1, outside)));
    CHECK(c->rotation_weights.eq(0.5).all().item<bool>());
    CHECK(c->translation_weights.eq(0.25).all().item<bool>());
  }
  CHECK(pair.weight_mass == Approx(0.5 * (128 - 15) / 128.0));
  CHECK(pair.flow_consistent_forward == Approx((128 - 15) / 128.0));
  CHECK(pair.flow_consistent_backward == Approx((128 - 15) / 128.0));
  // The overlay shows the checked weights: grid cell (3, 7) covers image pixels 24-31 x 56-63.
  CHECK(pair.confidence.at<float>(28, 60) == 0.0f);
  CHECK(pair.confidence.at<float>(28, 20) == 0.5f);
  // The model solved on the weights the check took away: the odometry must solve itself.
  CHECK_FALSE(pair.R_next_cur.defined());
  CHECK_FALSE(pair.t_next_cur.defined());
}

TEST_CASE("with the flow check off the model's weights and solve pass as they are, with the shares measured",
          "[pipeline][model][flow_consistency]") {
  const auto pair = patched_pair(true, false);
  for (const auto* c : {&pair.forward, &pair.backward}) {
    CHECK(c->rotation_weights.eq(0.5).all().item<bool>());
    CHECK(c->translation_weights.eq(0.25).all().item<bool>());
  }
  CHECK(pair.weight_mass == 0.5);
  CHECK(pair.flow_consistent_forward == Approx((128 - 15) / 128.0));
  CHECK(pair.confidence.at<float>(28, 60) == 0.5f);
  REQUIRE(pair.R_next_cur.defined());
  CHECK(pair.R_next_cur.equal(torch::eye(3, torch::kFloat64).unsqueeze(0)));
  CHECK(pair.solution_valid);
}

TEST_CASE("the flow check leaves a pair whose flows agree bit for bit as it was", "[pipeline][model][flow_consistency]") {
  const auto on = patched_pair(false, true), off = patched_pair(false, false);
  CHECK(on.flow_consistent_forward == 1.0);
  CHECK(on.flow_consistent_backward == 1.0);
  CHECK(on.forward.rotation_weights.equal(off.forward.rotation_weights));
  CHECK(on.forward.translation_weights.equal(off.forward.translation_weights));
  CHECK(on.backward.rotation_weights.equal(off.backward.rotation_weights));
  CHECK(on.backward.translation_weights.equal(off.backward.translation_weights));
  CHECK(on.forward.points.equal(off.forward.points));
  CHECK(on.forward.bearings.equal(off.forward.bearings));
  CHECK(on.weight_mass == off.weight_mass);
  REQUIRE(on.R_next_cur.defined());  // nothing was taken away: the model's solve stands
  CHECK(on.R_next_cur.equal(off.R_next_cur));
}

TEST_CASE("model correspondence options name the flow check's threshold that is out of range",
          "[pipeline][model][flow_consistency]") {
  NetworkCorrespondencesOptions options;
  options.flow_consistency.alpha2 = -1;
  CHECK_THROWS_WITH(options.validate(), Catch::Contains("model correspondences: flow consistency: alpha2 = -1 violates"));
}
