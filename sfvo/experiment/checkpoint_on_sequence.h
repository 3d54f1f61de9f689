#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "sfvo/dataset/samples.h"
#include "sfvo/model/sfvo_network.h"

namespace sfvo::experiment {

/// A trained checkpoint's network (eval mode, on the CPU) and one sequence's frame pairs at the size
/// the network was trained at: the set-up of every tool that measures a checkpoint on a sequence.
struct CheckpointOnSequence {
  model::SfvoNetwork network{nullptr};
  std::shared_ptr<const dataset::StereoSequence> sequence;
  std::shared_ptr<dataset::StereoPairDataset> pairs;
  int64_t height = 0, width = 0;  ///< the trained input size
};

/// Throws InputError naming the checkpoint or the sequence when either cannot be read.
/// `dense_ground_truth`: also load the sequence's disparity and flow (sfvo_synth data).
/// `solver_iterations` > 0 overrides the checkpoint's K; `height` and `width` > 0 the input size
/// (multiples of the network's size divisor; the trained size otherwise).
CheckpointOnSequence open_checkpoint_on_sequence(const std::string& checkpoint, const std::string& dataset_kind,
                                                 const std::string& root, const std::string& sequence,
                                                 bool dense_ground_truth, int solver_iterations = 0,
                                                 int64_t height = 0, int64_t width = 0);

}  // namespace sfvo::experiment
