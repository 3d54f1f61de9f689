#pragma once

#include <torch/torch.h>

#include <functional>
#include <string>
#include <vector>

#include "sfvo/model/sfvo_network.h"

namespace sfvo::bench {

struct GraphTiming {
  double ms_per_frame = 0.0;  ///< median over the timed replays, buffer copies included
  double peak_mib = -1.0;
  double reserved_mib = -1.0;
  std::string error;  ///< why no graph could be captured (empty when timed)
};

/// Captures `step` into a CUDA graph on a side stream of `device` (after three warm-up runs there:
/// cuDNN autotuning, cuBLAS handles and the allocator must settle before capture), then times
/// `warmup + iters` replays, each after `before_replay(k)` (k = 1, 2, ...) has refreshed the static
/// input buffers. Anything in `step` that synchronises with the host makes the capture fail:
/// `error` says what CUDA reported. Without CUDA LibTorch, returns that as the error.
GraphTiming time_cuda_graph(const std::function<void()>& step, const std::function<void(int)>& before_replay,
                            const torch::Device& device, int warmup, int iters);

/// One frame's step of the odometry loop (stereo of the new frame, the pair with the kept stereo of
/// the previous one, the PnP warm-started from the previous motion) through `time_cuda_graph`, over
/// the sequence `left`/`right` ([1, 3, H, W] each, on the GPU). Under the caller's autocast, if any.
/// `reuse_flow_features`: the flow model's CNN features of the new left image are kept for the next
/// step (false: recomputed, as before they were kept).
GraphTiming time_cuda_graph_step(model::SfvoNetwork& network, const std::vector<torch::Tensor>& left,
                                 const std::vector<torch::Tensor>& right, const torch::Tensor& intrinsics,
                                 const torch::Tensor& baseline, int warmup, int iters, bool reuse_flow_features);

}  // namespace sfvo::bench
