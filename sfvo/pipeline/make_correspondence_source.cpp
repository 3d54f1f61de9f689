#include "sfvo/pipeline/make_correspondence_source.h"

#include <cmath>
#include <utility>

#include "sfvo/core/error.h"
#include "sfvo/pipeline/classic_correspondences.h"
#include "sfvo/pipeline/cuda_graph_network.h"
#include "sfvo/pipeline/ground_truth_correspondences.h"
#include "sfvo/pipeline/network_correspondences.h"

namespace sfvo::pipeline {

void check_correspondence_choice(const std::string& kind, const CorrespondenceSourceSettings& settings,
                                 const std::string& flag) {
  if (kind != "model" && kind != "classic" && kind != "gt") {
    throw InputError(flag + ": expected model, classic or gt, got " + kind);
  }
  if (settings.cuda_graph && (kind != "model" || !settings.device.is_cuda())) {
    throw InputError("--cuda-graph: expected --device cuda and " + flag + " model, got --device " +
                     settings.device.str() + " and " + flag + " " + kind);
  }
  if (settings.check_flow_consistency && kind != "model") {
    throw InputError("--flow-consistency: expected " + flag + " model (it checks a model's flow), got " + flag + " " + kind);
  }
  for (const auto& [name, value] : {std::pair{"--flow-consistency-alpha1", settings.flow_consistency.alpha1},
                                    std::pair{"--flow-consistency-alpha2", settings.flow_consistency.alpha2}}) {
    if (!(std::isfinite(value) && value >= 0)) {
      throw InputError(std::string(name) + ": expected a finite value >= 0, got " + std::to_string(value));
    }
  }
}

std::unique_ptr<CorrespondenceSource> make_correspondence_source(const std::string& kind,
                                                                 const std::optional<SfvoModelFile>& model,
                                                                 const CorrespondenceSourceSettings& settings,
                                                                 const std::string& flag) {
  check_correspondence_choice(kind, settings, flag);
  if (kind == "model") {
    if (!model) throw InputError(flag + " model: expected an exported model (--model FILE), got none");
    NetworkCorrespondencesOptions options;
    options.width = static_cast<int>(model->input_width);
    options.height = static_cast<int>(model->input_height);
    options.size_divisor = static_cast<int>(model->size_divisor);
    options.min_disparity = model->min_disparity;
    options.device = settings.device;
    options.check_flow_consistency = settings.check_flow_consistency;
    options.flow_consistency = settings.flow_consistency;
    auto network = torchscript_network(*model);
    if (settings.cuda_graph) network = cuda_graph_network(network);
    return std::make_unique<NetworkCorrespondences>(network, options);
  }
  if (kind == "classic") {
    ClassicCorrespondencesOptions options;
    options.scale = settings.classic_scale;
    options.max_points = settings.max_points;
    return std::make_unique<ClassicCorrespondences>(options);
  }
  GroundTruthCorrespondencesOptions options;
  options.max_points = settings.max_points;
  return std::make_unique<GroundTruthCorrespondences>(options);
}

}  // namespace sfvo::pipeline
