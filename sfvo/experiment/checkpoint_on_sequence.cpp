#include "sfvo/experiment/checkpoint_on_sequence.h"

#include "sfvo/core/error.h"
#include "sfvo/dataset/open_sequence.h"
#include "sfvo/deploy/export.h"

namespace sfvo::experiment {

CheckpointOnSequence open_checkpoint_on_sequence(const std::string& checkpoint, const std::string& dataset_kind,
                                                 const std::string& root, const std::string& sequence,
                                                 bool dense_ground_truth, int solver_iterations, int64_t height,
                                                 int64_t width) {
  CheckpointOnSequence out;
  std::string config_json;
  out.network = deploy::network_from_checkpoint(checkpoint, &config_json, solver_iterations);
  out.network->eval();
  std::tie(out.height, out.width) = deploy::trained_input_size(config_json);
  if (height > 0 || width > 0) {
    const int64_t divisor = out.network->options().size_divisor();
    if (height <= 0 || width <= 0 || height % divisor != 0 || width % divisor != 0) {
      throw InputError(checkpoint + ": expected an input size of positive multiples of " + std::to_string(divisor) +
                       ", got " + std::to_string(width) + "x" + std::to_string(height));
    }
    out.height = height;
    out.width = width;
  }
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
