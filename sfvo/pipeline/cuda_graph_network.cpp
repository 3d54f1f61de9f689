#include "sfvo/pipeline/cuda_graph_network.h"

#include <optional>
#include <stdexcept>
#include <vector>

#include "sfvo/core/cuda_graph.h"

namespace sfvo::pipeline {

namespace {

// NetworkFields' tensors in the one order they take through the pair graph.
constexpr torch::Tensor NetworkFields::*kPairFields[] = {
    &NetworkFields::disparity_t,         &NetworkFields::disparity_t1,         &NetworkFields::flow_forward,
    &NetworkFields::flow_backward,       &NetworkFields::intrinsics,           &NetworkFields::rotation_forward,
    &NetworkFields::translation_forward, &NetworkFields::rotation_backward,    &NetworkFields::translation_backward,
    &NetworkFields::R_next_cur,          &NetworkFields::t_next_cur,           &NetworkFields::pose_valid};
constexpr size_t kPairFieldCount = sizeof(kPairFields) / sizeof(kPairFields[0]);

std::vector<torch::Tensor> flatten(const NetworkFields& f) {
  std::vector<torch::Tensor> v;
  for (const auto field : kPairFields) v.push_back(f.*field);
  return v;
}

NetworkFields unflatten(const std::vector<torch::Tensor>& v) {
  TORCH_CHECK(v.size() == kPairFieldCount, "cuda_graph_network: expected ", kPairFieldCount,
              " fields from the pair graph, got ", v.size());
  NetworkFields f;
  for (size_t i = 0; i < kPairFieldCount; ++i) f.*kPairFields[i] = v[i];
  return f;
}

class CudaGraphNetwork final : public CorrespondenceNetwork {
 public:
  explicit CudaGraphNetwork(std::shared_ptr<CorrespondenceNetwork> network) : network_(std::move(network)) {
    if (!network_) throw std::invalid_argument("cuda_graph_network: expected a network, got none");
  }

  StereoState stereo(const torch::Tensor& left, const torch::Tensor& right) override {
    if (!stereo_) {
      stereo_.emplace(
          [this](const std::vector<torch::Tensor>& in) {
            const auto s = network_->stereo(in[0], in[1]);
            return std::vector<torch::Tensor>{s.disparity, s.features, s.flow_features};
          },
          left.device());
    }
    const auto out = (*stereo_)({left, right});
    return {out.at(0), out.at(1), out.at(2)};
  }

  NetworkFields pair(const NetworkInputs& in, const StereoState& t, const StereoState& t1) override {
    const auto options = in.left_t.options();
    if (!pair_) {
      pair_.emplace(
          [this](const std::vector<torch::Tensor>& v) {
            NetworkInputs inputs;
            inputs.left_t = v[0];
            inputs.left_t1 = v[1];
            inputs.intrinsics = v[2];
            inputs.baseline_m = v[3];
            inputs.R_init = v[4];
            inputs.t_init = v[5];
            return flatten(network_->pair(inputs, {v[6], v[7], v[8]}, {v[9], v[10], v[11]}));
          },
          in.left_t.device());
    }
    // A defined warm start every frame, so that the first frame's identity and the later ones'
    // previous motions share one graph.
    const auto R_init = in.R_init.defined() ? in.R_init.to(options) : torch::eye(3, options).unsqueeze(0);
    const auto t_init = in.t_init.defined() ? in.t_init.to(options) : torch::zeros({1, 3}, options);
    return unflatten((*pair_)({in.left_t, in.left_t1, in.intrinsics.to(options), in.baseline_m.to(options), R_init,
                               t_init, t.disparity, t.features, t.flow_features, t1.disparity, t1.features,
                               t1.flow_features}));
  }

 private:
  std::shared_ptr<CorrespondenceNetwork> network_;
  // Made on the first call, on the device of its inputs.
  std::optional<GraphedFunction> stereo_, pair_;
};

}  // namespace

std::shared_ptr<CorrespondenceNetwork> cuda_graph_network(std::shared_ptr<CorrespondenceNetwork> network) {
  return std::make_shared<CudaGraphNetwork>(std::move(network));
}

}  // namespace sfvo::pipeline
