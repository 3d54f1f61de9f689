#pragma once

#include <torch/torch.h>

#include "sfvo/model/sfvo_network.h"

namespace sfvo::test {

/// Small SFVO network options for CPU tests: full-width UniMatch (so the fixture weights load) with
/// one transformer block, and a narrow confidence head.
model::SfvoNetworkOptions tiny_network_options(int64_t unimatch_layers = 1);

/// A textured fronto-parallel stereo scene seen at t and after the camera moved `forward_m` along
/// its optical axis (t+1): images [1, 3, H, W] in [0, 255] rendered by exact inverse warping of
/// one texture, with intrinsics [1, 4], baseline [1] and T_next_cur [1, 4, 4] (float32).
struct PlaneScene {
  model::SfvoInputs inputs;
  torch::Tensor T_next_cur;
  double depth_m = 0.0;
};
PlaneScene plane_scene(int64_t height, int64_t width, double depth_m, double forward_m, int64_t seed);

}  // namespace sfvo::test
