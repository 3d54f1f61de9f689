#include "tools/bench/cuda_graph_step.h"

#include "sfvo/core/cuda_graph.h"
#include "sfvo/core/cuda_memory.h"
#include "sfvo/core/timer.h"
#include "tools/bench/network_bench_support.h"

namespace sfvo::bench {

GraphTiming time_cuda_graph(const std::function<void()>& step, const std::function<void(int)>& before_replay,
                            const torch::Device& device, int warmup, int iters) {
  GraphTiming result;
  // The step reads and writes buffers of its own, so the graph has no inputs or outputs to copy. A
  // build without CUDA graphs throws from the first call, as a failed capture does.
  GraphedFunction graph(
      [&](const std::vector<torch::Tensor>&) {
        step();
        return std::vector<torch::Tensor>{};
      },
      device);
  try {
    graph({});
  } catch (const std::runtime_error& e) {
    result.error = e.what();
    return result;
  }
  std::vector<double> times;
  reset_peak_memory(device);
  for (int k = 1; k <= warmup + iters; ++k) {
    Stopwatch watch(device);
    before_replay(k);
    graph({});
    if (k > warmup) times.push_back(watch.elapsed_s() * 1e3);
  }
  result.ms_per_frame = median(times);
  const auto peaks = cuda_memory_peaks(device);
  result.peak_mib = peaks.allocated_mib;
  result.reserved_mib = peaks.reserved_mib;
  return result;
}

GraphTiming time_cuda_graph_step(model::SfvoNetwork& network, const std::vector<torch::Tensor>& left,
                                 const std::vector<torch::Tensor>& right, const torch::Tensor& intrinsics,
                                 const torch::Tensor& baseline, int warmup, int iters, bool reuse_flow_features) {
  const auto device = left.front().device();
  const auto options = left.front().options();
  const auto frame = [&](const std::vector<torch::Tensor>& v, int64_t k) { return v[k % v.size()]; };
  // The graph reads and writes these addresses on every replay.
  auto left_t = frame(left, 0).clone(), left_t1 = frame(left, 1).clone(), right_t1 = frame(right, 1).clone();
  const auto first = network->match_stereo(frame(left, 0), frame(right, 0));
  auto disparity_t = first.disparity.clone(), features_t = first.features.clone();
  auto flow_features_t = network->flow_features(frame(left, 0)).clone();
  auto R = torch::eye(3, options).unsqueeze(0), t = torch::zeros({1, 3}, options);
  torch::Tensor next_disparity, next_features, next_flow_features, R_out, t_out;
  const auto step = [&] {
    const auto next = network->match_stereo(left_t1, right_t1);
    model::SfvoInputs in;
    in.left_t = left_t;
    in.left_t1 = left_t1;
    in.intrinsics = intrinsics;
    in.baseline_m = baseline;
    in.R_init = R;
    in.t_init = t;
    if (reuse_flow_features) in.flow_features_t = flow_features_t;
    const auto out = network->forward_with_stereo(in, {disparity_t, features_t}, next);
    next_disparity = next.disparity;
    next_features = next.features;
    next_flow_features = out.flow_features_t1;
    R_out = out.pose.R_next_cur;
    t_out = out.pose.t_next_cur;
  };
  const auto advance = [&](int k) {
    if (k == 1) return;
    left_t.copy_(left_t1);
    left_t1.copy_(frame(left, k));
    right_t1.copy_(frame(right, k));
    disparity_t.copy_(next_disparity);
    features_t.copy_(next_features);
    flow_features_t.copy_(next_flow_features);
    R.copy_(R_out);
    t.copy_(t_out);
  };
  return time_cuda_graph(step, advance, device, warmup, iters);
}

}  // namespace sfvo::bench
