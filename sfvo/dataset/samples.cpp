#include "sfvo/dataset/samples.h"

#include "sfvo/core/number_text.h"
#include "sfvo/dataset/image_io.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <random>
#include <stdexcept>

namespace sfvo::dataset {
namespace {

// The crop-or-resize applied to every image and map of a sample.
struct Geometry {
  cv::Size out;
  bool resize = false;
  cv::Rect crop;
  double sx = 1.0, sy = 1.0;
};

cv::Mat apply(const Geometry& g, const cv::Mat& image, int interpolation) {
  if (g.resize) {
    cv::Mat out;
    cv::resize(image, out, g.out, 0, 0, interpolation);
    return out;
  }
  return image(g.crop).clone();
}

torch::Tensor field_tensor(const cv::Mat& values) {
  cv::Mat m = values.isContinuous() ? values : values.clone();
  const int c = m.channels();
  // A contiguous copy: the result must not alias the cv::Mat's memory.
  return torch::from_blob(m.data, {m.rows, m.cols, c}, torch::kFloat32)
      .permute({2, 0, 1})
      .clone(torch::MemoryFormat::Contiguous);  // [C, H, W]
}

torch::Tensor mask_tensor(const cv::Mat& valid) {
  cv::Mat m = valid.isContinuous() ? valid : valid.clone();
  return torch::from_blob(m.data, {1, m.rows, m.cols}, torch::kUInt8).gt(0).clone();  // [1, H, W]
}

// Photometric change of one image [3, H, W] in 0..255.
torch::Tensor augment(const torch::Tensor& image, double brightness, double contrast, double gamma) {
  torch::Tensor x = (image / 255.0).clamp(0.0, 1.0).pow(gamma);
  const torch::Tensor mean = x.mean();
  x = (x - mean) * contrast + mean;
  return (x * brightness * 255.0).clamp(0.0, 255.0);
}

torch::Tensor stack_or_undefined(const std::vector<StereoPairSample>& s, torch::Tensor StereoPairSample::*member) {
  std::vector<torch::Tensor> parts;
  for (const auto& sample : s) {
    if (!(sample.*member).defined()) return {};
    parts.push_back(sample.*member);
  }
  return torch::stack(parts);
}

}  // namespace

void SampleOptions::validate(const std::string& key_prefix) const {
  std::string problems;
  auto check = [&](bool ok, const std::string& message) {
    if (!ok) problems += (problems.empty() ? "" : "; ") + key_prefix + message;
  };
  check(stride >= 1, "stride = " + std::to_string(stride) + " violates >= 1");
  check(factor >= 1, "factor = " + std::to_string(factor) + " violates >= 1");
  check(width >= 0 && (factor < 1 || width % factor == 0),
        "width = " + std::to_string(width) + " violates a multiple of factor " + std::to_string(factor));
  check(height >= 0 && (factor < 1 || height % factor == 0),
        "height = " + std::to_string(height) + " violates a multiple of factor " + std::to_string(factor));
  check(resize_mode == "resize" || resize_mode == "center_crop" || resize_mode == "random_crop",
        "resize_mode = '" + resize_mode + "' violates one of resize, center_crop, random_crop");
  check(brightness >= 0.0 && brightness < 1.0, "brightness = " + number_text(brightness) + " violates 0 <= b < 1");
  check(contrast >= 0.0 && contrast < 1.0, "contrast = " + number_text(contrast) + " violates 0 <= c < 1");
  check(gamma >= 0.0 && gamma < 1.0, "gamma = " + number_text(gamma) + " violates 0 <= g < 1");
  if (!problems.empty()) throw std::invalid_argument(problems);
}

StereoPairDataset::StereoPairDataset(std::vector<std::shared_ptr<const StereoSequence>> sequences, SampleOptions options)
    : sequences_(std::move(sequences)), options_(std::move(options)) {
  options_.validate();
  const size_t stride = static_cast<size_t>(options_.stride);
  for (size_t s = 0; s < sequences_.size(); ++s) {
    const auto& seq = *sequences_[s];
    for (size_t i = 0; i + stride < seq.size(); ++i) {
      if (options_.require_pose && !(seq.has_ground_truth(i) && seq.has_ground_truth(i + stride))) continue;
      pairs_.push_back({s, i});
    }
  }
}

StereoPairSample StereoPairDataset::get(size_t k, uint64_t seed) const {
  const Pair& pair = pairs_.at(k);
  const StereoSequence& seq = *sequences_[pair.sequence];
  const size_t i = pair.frame;
  const size_t j = i + static_cast<size_t>(options_.stride);
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + k);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);

  const cv::Size in = seq.image_size();
  Geometry g;
  g.out = cv::Size(options_.width > 0 ? options_.width : in.width / options_.factor * options_.factor,
                   options_.height > 0 ? options_.height : in.height / options_.factor * options_.factor);
  StereoPairSample sample;
  sample.camera = seq.camera();
  if (options_.resize_mode == "resize") {
    g.resize = true;
    g.sx = static_cast<double>(g.out.width) / in.width;
    g.sy = static_cast<double>(g.out.height) / in.height;
    sample.camera = sample.camera.scaled(g.sx, g.sy);
  } else {
    if (g.out.width > in.width || g.out.height > in.height) {
      throw std::invalid_argument(seq.name() + ": crop " + std::to_string(g.out.width) + "x" + std::to_string(g.out.height) +
                                  " is larger than the images " + std::to_string(in.width) + "x" +
                                  std::to_string(in.height));
    }
    int left = (in.width - g.out.width) / 2, top = (in.height - g.out.height) / 2;
    if (options_.resize_mode == "random_crop") {
      left = std::uniform_int_distribution<int>(0, in.width - g.out.width)(rng);
      top = std::uniform_int_distribution<int>(0, in.height - g.out.height)(rng);
    }
    g.crop = cv::Rect(left, top, g.out.width, g.out.height);
    sample.camera = sample.camera.cropped(left, top);
  }
  const int image_interp = (g.sx < 1.0 || g.sy < 1.0) ? cv::INTER_AREA : cv::INTER_LINEAR;

  const StereoFrame a = seq.frame(i);
  const StereoFrame b = seq.frame(j);
  torch::Tensor* images[4] = {&sample.left, &sample.right, &sample.left_next, &sample.right_next};
  const cv::Mat* sources[4] = {&a.left, &a.right, &b.left, &b.right};
  double params[3] = {1.0, 1.0, 1.0};
  auto draw = [&]() {
    params[0] = 1.0 + options_.brightness * unit(rng);
    params[1] = 1.0 + options_.contrast * unit(rng);
    params[2] = 1.0 + options_.gamma * unit(rng);
  };
  if (options_.augment) draw();
  for (int n = 0; n < 4; ++n) {
    *images[n] = image_to_tensor(apply(g, *sources[n], image_interp));  // [3, H, W]
    if (options_.augment) {
      if (options_.augment_per_image && n > 0) draw();
      *images[n] = augment(*images[n], params[0], params[1], params[2]);
    }
  }
  sample.timestamp_ns = a.timestamp_ns;
  sample.timestamp_next_ns = b.timestamp_ns;
  sample.sequence = seq.name();
  sample.index = i;
  sample.has_pose = seq.has_ground_truth(i) && seq.has_ground_truth(j);
  if (sample.has_pose) sample.T_next_cur = seq.T_w_c(j).inverse() * seq.T_w_c(i);
  sample.T_next_cur_tensor = torch::from_blob(Eigen::Matrix4d(sample.T_next_cur.matrix().transpose()).data(), {4, 4},
                                              torch::kFloat64)
                                 .clone();  // [4, 4]; Eigen is column-major, hence the transpose

  if (options_.load_dense_ground_truth) {
    // Nearest-neighbour resampling keeps invalid pixels out of the maps; displacements scale with the image.
    const int nearest = cv::INTER_NEAREST_EXACT;
    auto put = [&](const std::optional<DenseField>& field, double su, double sv, torch::Tensor* values,
                   torch::Tensor* valid) {
      if (!field) return;
      cv::Mat v = apply(g, field->values, nearest);
      if (su != 1.0 || sv != 1.0) {
        std::vector<cv::Mat> channels;
        cv::split(v, channels);
        channels[0] *= su;
        if (channels.size() > 1) channels[1] *= sv;
        cv::merge(channels, v);
      }
      *values = field_tensor(v);
      *valid = mask_tensor(apply(g, field->valid, nearest));
    };
    const bool flows = options_.stride == 1;
    const DenseGroundTruth gt = seq.dense_ground_truth(
        i, DenseGroundTruth::kDisparity | DenseGroundTruth::kDepth | (flows ? DenseGroundTruth::kFlowForward : 0u));
    put(gt.disparity, g.sx, 1.0, &sample.disparity, &sample.disparity_valid);
    put(gt.depth, 1.0, 1.0, &sample.depth, &sample.depth_valid);
    if (flows) {
      put(gt.flow_fw, g.sx, g.sy, &sample.flow_fw, &sample.flow_fw_valid);
      put(seq.dense_ground_truth(j, DenseGroundTruth::kFlowBackward).flow_bw, g.sx, g.sy, &sample.flow_bw,
          &sample.flow_bw_valid);
    }
  }
  return sample;
}

StereoPairBatch collate(const std::vector<StereoPairSample>& samples) {
  if (samples.empty()) throw std::invalid_argument("collate: expected at least one sample, got none");
  for (const auto& s : samples) {
    if (s.left.sizes() != samples.front().left.sizes()) {
      throw std::invalid_argument("collate: expected samples of one size " + std::to_string(samples.front().left.size(2)) +
                                  "x" + std::to_string(samples.front().left.size(1)) + ", got " +
                                  std::to_string(s.left.size(2)) + "x" + std::to_string(s.left.size(1)) + " from " +
                                  s.sequence);
    }
  }
  StereoPairBatch batch;
  batch.left = stack_or_undefined(samples, &StereoPairSample::left);
  batch.right = stack_or_undefined(samples, &StereoPairSample::right);
  batch.left_next = stack_or_undefined(samples, &StereoPairSample::left_next);
  batch.right_next = stack_or_undefined(samples, &StereoPairSample::right_next);
  batch.T_next_cur = stack_or_undefined(samples, &StereoPairSample::T_next_cur_tensor);
  batch.disparity = stack_or_undefined(samples, &StereoPairSample::disparity);
  batch.disparity_valid = stack_or_undefined(samples, &StereoPairSample::disparity_valid);
  batch.depth = stack_or_undefined(samples, &StereoPairSample::depth);
  batch.depth_valid = stack_or_undefined(samples, &StereoPairSample::depth_valid);
  batch.flow_fw = stack_or_undefined(samples, &StereoPairSample::flow_fw);
  batch.flow_fw_valid = stack_or_undefined(samples, &StereoPairSample::flow_fw_valid);
  batch.flow_bw = stack_or_undefined(samples, &StereoPairSample::flow_bw);
  batch.flow_bw_valid = stack_or_undefined(samples, &StereoPairSample::flow_bw_valid);
  std::vector<torch::Tensor> intrinsics;
  std::vector<double> baselines;
  std::vector<uint8_t> pose_valid;
  for (const auto& s : samples) {
    intrinsics.push_back(s.camera.intrinsics(torch::kFloat32));
    baselines.push_back(s.camera.baseline_m);
    pose_valid.push_back(s.has_pose ? 1 : 0);
    batch.sequences.push_back(s.sequence);
    batch.indices.push_back(s.index);
    batch.timestamps_ns.push_back(s.timestamp_ns);
  }
  batch.intrinsics = torch::stack(intrinsics);  // [B, 4]
  batch.baseline_m = torch::tensor(baselines, torch::kFloat64).to(torch::kFloat32);  // [B]
  batch.pose_valid = torch::tensor(std::vector<int64_t>(pose_valid.begin(), pose_valid.end())).gt(0);  // [B]
  return batch;
}

}  // namespace sfvo::dataset
