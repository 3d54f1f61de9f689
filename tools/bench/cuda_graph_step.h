#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "sfvo/model/sfvo_network.h"

namespace sfvo::bench {

struct GraphTiming {
  double ms_per_frame = 0.0;
  double peak_mib = -1.0;
  std::string error;  ///< why no graph could be captured (empty when timed)
};

/// Captures one frame's step of the odometry loop (stereo of the new frame, the pair with the kept
/// stereo of the previous one, the PnP warm-started from the previous motion) into a CUDA graph
/// over static buffers, then replays it over the sequence `left`/`right` ([1, 3, H, W] each, on
/// the GPU), timing each frame with its buffer copies. Under the caller's autocast, if any.
/// Anything that synchronises with the host inside the step makes the capture fail: `error` says
/// what CUDA reported. Without CUDA LibTorch, returns that as the error.
GraphTiming time_cuda_graph_step(model::SfvoNetwork& network, const std::vector<torch::Tensor>& left,
                                 const std::vector<torch::Tensor>& right, const torch::Tensor& intrinsics,
                                 const torch::Tensor& baseline, int warmup, int iters);

}  // namespace sfvo::bench
