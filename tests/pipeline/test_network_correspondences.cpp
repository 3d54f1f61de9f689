#include <catch2/catch.hpp>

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
