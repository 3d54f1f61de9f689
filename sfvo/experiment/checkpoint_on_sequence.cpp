#include "sfvo/experiment/checkpoint_on_sequence.h"

#include "sfvo/dataset/open_sequence.h"
#include "sfvo/deploy/export.h"

namespace sfvo::experiment {

CheckpointOnSequence open_checkpoint_on_sequence(const std::string& checkpoint, const std::string& dataset_kind,
                                                 const std::string& root, const std::string& sequence,
                                                 bool dense_ground_truth, int solver_iterations) {
  CheckpointOnSequence out;
  std::string config_json;
  out.network = deploy::network_from_checkpoint(checkpoint, &config_json, solver_iterations);
  out.network->eval();
  std::tie(out.height, out.width) = deploy::trained_input_size(config_json);
  out.sequence = dataset::open_sequence(dataset_kind, root, sequence);
  dataset::SampleOptions samples;
  samples.width = static_cast<int>(out.width);
  samples.height = static_cast<int>(out.height);
  samples.factor = static_cast<int>(out.network->options().size_divisor());
  samples.load_dense_ground_truth = dense_ground_truth;
  out.pairs = std::make_shared<dataset::StereoPairDataset>(std::vector{out.sequence}, samples);
  return out;
}

}  // namespace sfvo::experiment
