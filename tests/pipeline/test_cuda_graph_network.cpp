#include <catch2/catch.hpp>

#include <stdexcept>

#include "sfvo/pipeline/cuda_graph_network.h"
#include "tests/support.h"

namespace {

using sfvo::pipeline::NetworkFields;
using sfvo::pipeline::NetworkInputs;
using sfvo::pipeline::StereoState;

// Stands in for a model: every field depends on the inputs it would in a real one (both frames'
// stereo, both images, the warm start), through enough kernels that a stale buffer would show.
class ArithmeticNetwork final : public sfvo::pipeline::CorrespondenceNetwork {
 public:
  StereoState stereo(const torch::Tensor& left, const torch::Tensor& right) override {
    const auto features = torch::avg_pool2d(left - 0.5 * right, 8);  // [1, 3, h, w]
    return {features.mean(1, true).abs() + 1.0, features, torch::Tensor()};
  }
  NetworkFields pair(const NetworkInputs& in, const StereoState& t, const StereoState& t1) override {
    NetworkFields f;
    f.disparity_t = t.disparity;
    f.disparity_t1 = t1.disparity * in.baseline_m.view({1, 1, 1, 1});
    const auto motion = torch::avg_pool2d(in.left_t1 - in.left_t, 8).narrow(1, 0, 2);  // [1, 2, h, w]
    f.flow_forward = motion + t1.features.narrow(1, 0, 2);
    f.flow_backward = -motion;
    f.intrinsics = in.intrinsics / 8.0;
    f.rotation_forward = torch::sigmoid(t.features.sum(1, true));
    f.rotation_backward = torch::sigmoid(t1.features.sum(1, true));
    f.R_next_cur = in.R_init.matmul(in.R_init);
    f.t_next_cur = in.t_init + f.flow_forward.mean();
    f.pose_valid = f.t_next_cur.isfinite().all(1);
    return f;  // translation maps undefined, as a coupled model's
  }
};

}  // namespace

TEST_CASE("a CUDA-graph network wants a network to wrap", "[pipeline][cuda_graph]") {
  CHECK_THROWS_AS(sfvo::pipeline::cuda_graph_network(nullptr), std::invalid_argument);
}

TEST_CASE("over a sequence, a CUDA-graph network gives what the network it wraps gives", "[pipeline][cuda_graph][cuda]") {
  if (!sfvo::test::cuda_or_skip()) return;
  torch::NoGradGuard no_grad;
  torch::manual_seed(11);
  const auto options = torch::TensorOptions().device(torch::kCUDA, 0);
  auto plain = std::make_shared<ArithmeticNetwork>();
  auto graphed = sfvo::pipeline::cuda_graph_network(plain);
  std::vector<torch::Tensor> left, right;
  for (int k = 0; k < 4; ++k) {
    left.push_back(torch::rand({1, 3, 64, 96}, options) * 255);
    right.push_back(torch::rand({1, 3, 64, 96}, options) * 255);
  }
  NetworkInputs in;
  in.intrinsics = torch::tensor({{500.0f, 500.0f, 48.0f, 32.0f}}).to(options.device());
  in.baseline_m = torch::tensor({0.54f}).to(options.device());
  auto kept_plain = plain->stereo(left[0], right[0]);
  auto kept_graphed = graphed->stereo(left[0], right[0]);
  for (int k = 1; k < 4; ++k) {
    CAPTURE(k);
    const auto next_plain = plain->stereo(left[k], right[k]);
    const auto next_graphed = graphed->stereo(left[k], right[k]);
    CHECK(torch::allclose(next_graphed.features, next_plain.features));
    in.left_t = left[k - 1];
    in.left_t1 = left[k];
    // The first pair without a warm start (the identity), the later ones with one.
    in.R_init = k == 1 ? torch::Tensor() : torch::eye(3, options).unsqueeze(0) * (1.0 + 0.1 * k);
    in.t_init = k == 1 ? torch::Tensor() : torch::full({1, 3}, 0.5 * k, options);
    NetworkInputs plain_in = in;
    if (k == 1) {
      plain_in.R_init = torch::eye(3, options).unsqueeze(0);
      plain_in.t_init = torch::zeros({1, 3}, options);
    }
    const auto want = plain->pair(plain_in, kept_plain, next_plain);
    const auto got = graphed->pair(in, kept_graphed, next_graphed);
    CHECK(torch::allclose(got.disparity_t1, want.disparity_t1));
    CHECK(torch::allclose(got.flow_forward, want.flow_forward));
    CHECK(torch::allclose(got.flow_backward, want.flow_backward));
    CHECK(torch::allclose(got.rotation_backward, want.rotation_backward));
    CHECK(torch::allclose(got.R_next_cur, want.R_next_cur));
    CHECK(torch::allclose(got.t_next_cur, want.t_next_cur));
    CHECK_FALSE(got.translation_forward.defined());
    // The kept stereo of the previous frame is not overwritten by this frame's replay.
    CHECK(torch::allclose(kept_graphed.disparity, kept_plain.disparity));
    kept_plain = next_plain;
    kept_graphed = next_graphed;
  }
}
