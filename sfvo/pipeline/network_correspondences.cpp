#include "sfvo/pipeline/network_correspondences.h"

#include <opencv2/imgproc.hpp>

#include <stdexcept>

#include "sfvo/core/error.h"
#include "sfvo/core/timer.h"
#include "sfvo/dataset/image_io.h"
#include "sfvo/geometry/dense_correspondences.h"
#include "sfvo/geometry/flow_consistency.h"
#include "sfvo/pipeline/cv_tensor.h"

namespace sfvo::pipeline {

void NetworkCorrespondencesOptions::validate() const {
  std::string problems;
  auto rule = [&](bool ok, const std::string& what) {
    if (!ok) problems += (problems.empty() ? "" : "; ") + what;
  };
  rule(size_divisor > 0, "model correspondences: size_divisor = " + std::to_string(size_divisor) + " violates > 0");
  rule(width >= 0 && (width == 0 || width % std::max(size_divisor, 1) == 0),
       "model correspondences: width = " + std::to_string(width) + " violates 0 or a multiple of " +
           std::to_string(size_divisor));
  rule(height >= 0 && (height == 0 || height % std::max(size_divisor, 1) == 0),
       "model correspondences: height = " + std::to_string(height) + " violates 0 or a multiple of " +
           std::to_string(size_divisor));
  rule(min_disparity > 0, "model correspondences: min_disparity violates > 0");
  try {
    flow_consistency.validate();
  } catch (const std::invalid_argument& e) {
    rule(false, std::string("model correspondences: ") + e.what());
  }
  if (!problems.empty()) throw std::invalid_argument(problems);
}

std::pair<int, int> network_input_size(int width, int height, const NetworkCorrespondencesOptions& options) {
  int w = options.width, h = options.height;
  if (w == 0 && h != 0) w = static_cast<int>(std::lround(static_cast<double>(width) * h / height));
  if (h == 0 && w != 0) h = static_cast<int>(std::lround(static_cast<double>(height) * w / width));
  if (w == 0) w = width;
  if (h == 0) h = height;
  w -= w % options.size_divisor;
  h -= h % options.size_divisor;
  if (w <= 0 || h <= 0) {
    throw InputError("model correspondences: a " + std::to_string(width) + "x" + std::to_string(height) +
                     " image leaves no " + std::to_string(options.size_divisor) + "-pixel multiple to run the network on");
  }
  return {w, h};
}

NetworkCorrespondences::NetworkCorrespondences(std::shared_ptr<CorrespondenceNetwork> network,
                                               const NetworkCorrespondencesOptions& options)
    : network_(std::move(network)), options_(options) {
  options_.validate();
  if (!network_) throw std::invalid_argument("model correspondences: expected a network, got none");
}

FramePair NetworkCorrespondences::pair(const dataset::StereoSequence& sequence, size_t i, StageTimings& timings) {
  // On the model's device: a CUDA stopwatch waits for the queued kernels, so that each stage's
  // time is its own rather than landing in the first stage that reads a result on the host.
  Stopwatch watch(options_.device);
  const dataset::StereoFrame a = sequence.frame(i), b = sequence.frame(i + 1);
  const int W = a.left.cols, H = a.left.rows;
  const auto [w, h] = network_input_size(W, H, options_);
  const StereoCamera camera = sequence.camera().scaled(static_cast<double>(w) / W, static_cast<double>(h) / H);
  auto prepare = [&, w = w, h = h](const cv::Mat& image) {
    cv::Mat resized;
    if (image.cols == w && image.rows == h) {
      resized = image;
    } else {
      cv::resize(image, resized, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    }
    return dataset::image_to_tensor(resized).unsqueeze(0).to(options_.device);  // [1, 3, h, w]
  };
  // Frame t was the last pair's t+1: its stereo is kept, and so is its left image as the network
  // takes it; its right image is not needed again.
  const bool reuse = cached_.disparity.defined() && cached_index_ == i;
  NetworkInputs inputs;
  inputs.left_t = reuse ? cached_left_ : prepare(a.left);
  if (!reuse) inputs.right_t = prepare(a.right);
  inputs.left_t1 = prepare(b.left);
  inputs.right_t1 = prepare(b.right);
  inputs.intrinsics = camera.intrinsics().unsqueeze(0).to(options_.device);  // [1, 4]
  inputs.baseline_m = torch::tensor({camera.baseline_m}, torch::kFloat32).to(options_.device);
  inputs.R_init = torch::from_blob(Eigen::Matrix3d(warm_start_.linear().transpose()).data(), {1, 3, 3}, torch::kFloat64)
                      .to(options_.device, torch::kFloat32);  // row-major copy of R
  inputs.t_init = torch::tensor({warm_start_.translation().x(), warm_start_.translation().y(), warm_start_.translation().z()},
                                torch::kFloat64).view({1, 3}).to(options_.device, torch::kFloat32);
  timings.emplace_back("load", watch.elapsed_s());

  watch.restart();
  NetworkFields fields;
  {
    torch::NoGradGuard no_grad;
    const StereoState stereo_t = reuse ? cached_ : network_->stereo(inputs.left_t, inputs.right_t);
    const StereoState stereo_t1 = network_->stereo(inputs.left_t1, inputs.right_t1);
    timings.emplace_back("stereo", watch.elapsed_s());
    watch.restart();
    fields = network_->pair(inputs, stereo_t, stereo_t1);
    cached_ = stereo_t1;
    cached_left_ = inputs.left_t1;
    cached_index_ = i + 1;
  }
  timings.emplace_back("pair", watch.elapsed_s());

  watch.restart();
  const auto cpu = [](const torch::Tensor& t) { return t.defined() ? t.to(torch::kCPU, torch::kFloat64) : t; };
  const auto dense = dense_correspondences(cpu(fields.disparity_t), cpu(fields.disparity_t1), cpu(fields.flow_forward),
                                           cpu(fields.flow_backward), cpu(fields.intrinsics),
                                           torch::tensor({camera.baseline_m}, torch::kFloat64), options_.min_disparity);
  FramePair out;
  // Measured with the check off too, so that the health file shows which pairs it would touch.
  const auto consistency = flow_consistency(cpu(fields.flow_forward), cpu(fields.flow_backward), options_.flow_consistency);
  out.flow_consistent_forward = consistency.forward_share.item<double>();
  out.flow_consistent_backward = consistency.backward_share.item<double>();
  // The four maps as the solver gets them, [1, h*w] float64 (translation undefined for a coupled
  // model): with the check, zero where the flow is inconsistent. `where`, not a product, so that
  // the zeroed weights are exact.
  bool removed_weight = false;
  auto weights = [&](const torch::Tensor& map, const torch::Tensor& consistent, const DenseDirection& d) {
    if (!map.defined()) return torch::Tensor();
    const auto all = cpu(map).flatten(1);
    if (!options_.check_flow_consistency) return all;
    const auto keep = consistent.flatten(1);  // [1, h*w]
    removed_weight = removed_weight || (d.valid & ~keep & (all != 0)).any().item<bool>();
    return torch::where(keep, all, torch::zeros_like(all));
  };
  const auto rotation_fw = weights(fields.rotation_forward, consistency.forward, dense.forward);
  const auto translation_fw = weights(fields.translation_forward, consistency.forward, dense.forward);
  const auto rotation_bw = weights(fields.rotation_backward, consistency.backward, dense.backward);
  const auto translation_bw = weights(fields.translation_backward, consistency.backward, dense.backward);
  out.forward = compact_direction(dense.forward.points, dense.forward.bearings, dense.forward.valid, rotation_fw, 0,
                                  translation_fw);
  out.backward = compact_direction(dense.backward.points, dense.backward.bearings, dense.backward.valid, rotation_bw, 0,
                                   translation_bw);
  const int64_t gh = fields.disparity_t.size(2), gw = fields.disparity_t.size(3);
  out.camera = camera.scaled(static_cast<double>(gw) / w, static_cast<double>(gh) / h);
  // The share of the image the model trusts: the mean of the rotation maps over valid pixels of both frames.
  const auto mass = [&](const torch::Tensor& map, const DenseDirection& d) {
    return (map * d.valid.to(torch::kFloat64)).mean().item<double>();
  };
  out.weight_mass = 0.5 * (mass(rotation_fw, dense.forward) + mass(rotation_bw, dense.backward));
  const auto confidence = (rotation_fw.view({gh, gw}) * dense.forward.valid[0].view({gh, gw}).to(torch::kFloat64))
                              .to(torch::kFloat32);
  cv::resize(tensor_to_mat(confidence), out.confidence, a.left.size(), 0, 0, cv::INTER_NEAREST);
  out.image = a.left;
  // The model's own solve used the weights the check took away: the odometry solves again instead.
  if (fields.R_next_cur.defined() && !removed_weight) {
    out.R_next_cur = cpu(fields.R_next_cur);
    out.t_next_cur = cpu(fields.t_next_cur);
    out.solution_valid = fields.pose_valid.to(torch::kCPU).all().item<bool>();
  }
  timings.emplace_back("correspondences", watch.elapsed_s());
  return out;
}

}  // namespace sfvo::pipeline
