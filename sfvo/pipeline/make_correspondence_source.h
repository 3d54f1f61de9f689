#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "sfvo/geometry/flow_consistency.h"
#include "sfvo/pipeline/correspondence_source.h"
#include "sfvo/pipeline/model_file.h"

namespace sfvo::pipeline {

/// The settings of the three correspondence sources that a command line chooses between.
struct CorrespondenceSourceSettings {
  /// model: where the exported model runs, and whether its per-frame work replays from CUDA graphs.
  torch::Device device = torch::kCPU;
  bool cuda_graph = false;
  /// model: the forward-backward flow check (NetworkCorrespondencesOptions::check_flow_consistency)
  /// and its thresholds, which also set the consistent shares measured without it.
  bool check_flow_consistency = false;
  FlowConsistencyOptions flow_consistency;
  /// classic: the working resolution (0: auto).
  double classic_scale = 0.0;
  /// classic and gt: correspondences kept per direction (0: all valid pixels). An exported model
  /// keeps its own.
  int64_t max_points = 6000;
};

/// Throws InputError naming `flag` when `kind` is not model, classic or gt, when cuda_graph is
/// asked for other than a model on a CUDA device, when the flow check is asked for other than a
/// model, and naming --flow-consistency-alpha1 or -alpha2 when a threshold is negative or not
/// finite: the checks make_correspondence_source makes, for a command line to make before it loads
/// anything.
void check_correspondence_choice(const std::string& kind, const CorrespondenceSourceSettings& settings,
                                 const std::string& flag = "--correspondence");

/// "model" (the exported model, which must be given), "classic" (SGBM + DIS flow) or "gt" (the
/// dataset's ground truth). Throws InputError as check_correspondence_choice does, and for "model"
/// without a model.
std::unique_ptr<CorrespondenceSource> make_correspondence_source(const std::string& kind,
                                                                 const std::optional<SfvoModelFile>& model,
                                                                 const CorrespondenceSourceSettings& settings,
                                                                 const std::string& flag = "--correspondence");

}  // namespace sfvo::pipeline
