#pragma once

#include <memory>

#include "sfvo/pipeline/network_correspondences.h"

namespace sfvo::pipeline {

/// `network` with both of its methods replayed from CUDA graphs (sfvo/core/cuda_graph.h): the
/// per-frame stereo and the pair are each captured on their first call (and again if the input
/// size changes) and replayed after that, so that a frame costs the GPU's time rather than the
/// host's dispatch of a thousand kernels. Outputs are the network's, cloned out of the graphs. An
/// undefined warm start is passed as the identity. The network must run on CUDA and must not
/// synchronise with the host inside its methods (the exported models and the fused solver do not).
/// Throws std::runtime_error on the first call whose capture fails, with CUDA's reason.
std::shared_ptr<CorrespondenceNetwork> cuda_graph_network(std::shared_ptr<CorrespondenceNetwork> network);

}  // namespace sfvo::pipeline
