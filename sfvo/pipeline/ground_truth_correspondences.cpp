#include "sfvo/pipeline/ground_truth_correspondences.h"

#include <limits>
#include <stdexcept>

#include "sfvo/core/error.h"
#include "sfvo/core/timer.h"
#include "sfvo/geometry/dense_correspondences.h"
#include "sfvo/pipeline/cv_tensor.h"

namespace sfvo::pipeline {

void GroundTruthCorrespondencesOptions::validate() const {
  if (!(min_disparity > 0)) throw std::invalid_argument("gt correspondences: min_disparity must be > 0");
  if (max_points < 0) throw std::invalid_argument("gt correspondences: max_points must be >= 0");
}

GroundTruthCorrespondences::GroundTruthCorrespondences(const GroundTruthCorrespondencesOptions& options)
    : options_(options) {
  options_.validate();
}

namespace {

[[noreturn]] void missing(const dataset::StereoSequence& sequence, size_t i, const char* field) {
  throw InputError(sequence.name() + ": frame " + std::to_string(i) + " has no ground-truth " + field +
                   "; --correspondence gt expected a sequence with dense ground truth (sfvo_synth writes it for the "
                   "colour cameras), got none");
}

}  // namespace

GroundTruthCorrespondences::Frame GroundTruthCorrespondences::load(const dataset::StereoSequence& sequence,
                                                                   size_t i) const {
  using Field = dataset::DenseGroundTruth::Field;
  const auto gt = sequence.dense_ground_truth(i, Field::kDisparity | Field::kFlowForward | Field::kFlowBackward);
  Frame f;
  f.index = i;
  if (!gt.disparity) missing(sequence, i, "disparity");
  f.disparity = field_to_tensor(*gt.disparity, 0.0f).unsqueeze(0);  // [1, H, W]
  // NaN marks flow without a valid ground truth (occluded in the other frame).
  if (gt.flow_fw) f.flow_fw = field_to_tensor(*gt.flow_fw, std::numeric_limits<float>::quiet_NaN()).unsqueeze(0);
  if (gt.flow_bw) f.flow_bw = field_to_tensor(*gt.flow_bw, std::numeric_limits<float>::quiet_NaN()).unsqueeze(0);
  f.image = sequence.frame(i).left;
  return f;
}

FramePair GroundTruthCorrespondences::pair(const dataset::StereoSequence& sequence, size_t i, StageTimings& timings) {
  Stopwatch watch;
  Frame current = (cached_ && cached_->index == i) ? *cached_ : load(sequence, i);
  Frame next = load(sequence, i + 1);
  if (!current.flow_fw.defined()) missing(sequence, i, "forward flow");
  if (!next.flow_bw.defined()) missing(sequence, i + 1, "backward flow");
  timings.emplace_back("load", watch.elapsed_s());

  watch.restart();
  const auto camera = sequence.camera();
  const auto intrinsics = camera.intrinsics(torch::kFloat64).unsqueeze(0);             // [1, 4]
  const auto baseline = torch::tensor({camera.baseline_m}, torch::dtype(torch::kFloat64));  // [1]
  const auto dense = dense_correspondences(current.disparity.to(torch::kFloat64), next.disparity.to(torch::kFloat64),
                                           current.flow_fw.to(torch::kFloat64), next.flow_bw.to(torch::kFloat64),
                                           intrinsics, baseline, options_.min_disparity);
  const auto ones_f = torch::ones_like(dense.forward.valid, torch::kFloat64);
  const auto ones_b = torch::ones_like(dense.backward.valid, torch::kFloat64);
  FramePair out;
  out.forward = compact_direction(dense.forward.points, dense.forward.bearings, dense.forward.valid, ones_f,
                                  options_.max_points);
  out.backward = compact_direction(dense.backward.points, dense.backward.bearings, dense.backward.valid, ones_b,
                                   options_.max_points);
  out.camera = camera;
  out.weight_mass = 0.5 * (dense.forward.valid.to(torch::kFloat64).mean().item<double>() +
                           dense.backward.valid.to(torch::kFloat64).mean().item<double>());
  const int64_t H = current.disparity.size(1), W = current.disparity.size(2);
  out.confidence = tensor_to_mat(dense.forward.valid.to(torch::kFloat32).view({H, W}));
  out.image = current.image;
  timings.emplace_back("correspondences", watch.elapsed_s());
  cached_ = std::move(next);
  return out;
}

}  // namespace sfvo::pipeline
