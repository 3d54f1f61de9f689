#include "sfvo/pipeline/classic_correspondences.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "sfvo/core/timer.h"
#include "sfvo/geometry/dense_correspondences.h"
#include "sfvo/pipeline/cv_tensor.h"

namespace sfvo::pipeline {

void ClassicCorrespondencesOptions::validate() const {
  std::ostringstream problems;
  if (!(scale >= 0 && scale <= 1)) problems << " scale = " << scale << " violates 0 <= scale <= 1 (0: auto);";
  if (num_disparities < 0 || num_disparities % 16 != 0) {
    problems << " num_disparities = " << num_disparities << " violates a multiple of 16 (0: auto);";
  }
  if (block_size < 1 || block_size % 2 == 0) problems << " block_size = " << block_size << " violates odd and >= 1;";
  if (!(min_disparity > 0)) problems << " min_disparity = " << min_disparity << " violates > 0;";
  if (!(sigma_lr > 0)) problems << " sigma_lr = " << sigma_lr << " violates > 0;";
  if (!(sigma_fb > 0)) problems << " sigma_fb = " << sigma_fb << " violates > 0;";
  if (max_points < 0) problems << " max_points = " << max_points << " violates >= 0;";
  if (!problems.str().empty()) throw std::invalid_argument("classic correspondences:" + problems.str());
}

ClassicCorrespondences::ClassicCorrespondences(const ClassicCorrespondencesOptions& options) : options_(options) {
  options_.validate();
  dis_ = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_MEDIUM);
}

cv::Size ClassicCorrespondences::working_size(const cv::Size& size) const {
  double scale = options_.scale;
  if (scale == 0) {
    scale = 1.0;
    while (scale > 0.25 && size.width * scale > 700) scale *= 0.5;
  }
  return {std::max(16, static_cast<int>(std::lround(size.width * scale))),
          std::max(16, static_cast<int>(std::lround(size.height * scale)))};
}

namespace {

cv::Mat to_gray(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  return gray;
}

cv::Mat sgbm_to_float(const cv::Mat& fixed_point) {
  cv::Mat disparity;
  fixed_point.convertTo(disparity, CV_32F, 1.0 / 16.0);
  // SGBM marks pixels without a match with (min_disparity - 1) · 16, i.e. negative values.
  cv::threshold(disparity, disparity, 0.0, 0.0, cv::THRESH_TOZERO);
  return disparity;
}

// Samples `field` at x + dx(x), y + dy(x) bilinearly; NaN outside the image.
cv::Mat sample_at(const cv::Mat& field, const cv::Mat& map_x, const cv::Mat& map_y) {
  cv::Mat out;
  cv::remap(field, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar::all(std::numeric_limits<double>::quiet_NaN()));
  return out;
}

// exp(-e²/sigma²) with NaN (no value) mapped to 0.
cv::Mat gaussian_weight(const cv::Mat& error, double sigma) {
  cv::Mat w;
  cv::exp(-error.mul(error) / (sigma * sigma), w);
  cv::patchNaNs(w, 0.0);
  return w;
}

// Forward-backward round trip |f(x) + g(x + f(x))| of flow f against the opposite flow g.
cv::Mat round_trip_error(const cv::Mat& f, const cv::Mat& g) {
  cv::Mat map(f.size(), CV_32FC2);
  for (int y = 0; y < f.rows; ++y) {
    const auto* fr = f.ptr<cv::Vec2f>(y);
    auto* mr = map.ptr<cv::Vec2f>(y);
    for (int x = 0; x < f.cols; ++x) mr[x] = cv::Vec2f(x + fr[x][0], y + fr[x][1]);
  }
  cv::Mat g_at;
  cv::remap(g, g_at, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar::all(std::numeric_limits<double>::quiet_NaN()));
  cv::Mat sum = f + g_at, error;
  std::vector<cv::Mat> uv;
  cv::split(sum, uv);
  cv::magnitude(uv[0], uv[1], error);
  return error;
}

}  // namespace

ClassicCorrespondences::Frame ClassicCorrespondences::prepare(const dataset::StereoSequence& sequence, size_t i,
                                                              StageTimings& timings) {
  Stopwatch watch;
  const auto stereo = sequence.frame(i);
  const cv::Size size = working_size(stereo.left.size());
  Frame f;
  f.index = i;
  cv::Mat right;
  cv::resize(stereo.left, f.image, size, 0, 0, cv::INTER_AREA);
  cv::resize(stereo.right, right, size, 0, 0, cv::INTER_AREA);
  f.gray = to_gray(f.image);
  right = to_gray(right);
  timings.emplace_back("load", watch.elapsed_s());

  watch.restart();
  if (!sgbm_) {
    const int num = options_.num_disparities > 0 ? options_.num_disparities : std::max(16, (size.width / 5 + 15) / 16 * 16);
    const int area = options_.block_size * options_.block_size;
    sgbm_ = cv::StereoSGBM::create(0, num, options_.block_size, 8 * area, 32 * area, -1, 63, 10, 100, 2,
                                   cv::StereoSGBM::MODE_SGBM_3WAY);
  }
  cv::Mat fixed_left, fixed_right, left_flipped, right_flipped;
  sgbm_->compute(f.gray, right, fixed_left);
  // The right view's disparity: match the mirrored pair with the roles swapped, then mirror back.
  cv::flip(f.gray, left_flipped, 1);
  cv::flip(right, right_flipped, 1);
  sgbm_->compute(right_flipped, left_flipped, fixed_right);
  cv::flip(fixed_right, fixed_right, 1);
  f.disparity = sgbm_to_float(fixed_left);
  const cv::Mat disparity_right = sgbm_to_float(fixed_right);
  // Left-right check: the right pixel x - d_L(x) should see the same disparity.
  cv::Mat map_x(size, CV_32FC1), map_y(size, CV_32FC1);
  for (int y = 0; y < size.height; ++y) {
    const float* d = f.disparity.ptr<float>(y);
    float* mx = map_x.ptr<float>(y);
    float* my = map_y.ptr<float>(y);
    for (int x = 0; x < size.width; ++x) {
      mx[x] = static_cast<float>(x) - d[x];
      my[x] = static_cast<float>(y);
    }
  }
  cv::Mat lr_error = cv::abs(f.disparity - sample_at(disparity_right, map_x, map_y));
  f.lr_weight = gaussian_weight(lr_error, options_.sigma_lr);
  f.lr_weight.setTo(0.0, f.disparity < options_.min_disparity);
  timings.emplace_back("disparity", watch.elapsed_s());
  return f;
}

FramePair ClassicCorrespondences::pair(const dataset::StereoSequence& sequence, size_t i, StageTimings& timings) {
  Frame current = (cached_ && cached_->index == i) ? *cached_ : prepare(sequence, i, timings);
  Frame next = prepare(sequence, i + 1, timings);

  Stopwatch watch;
  cv::Mat flow_fw, flow_bw;
  dis_->calc(current.gray, next.gray, flow_fw);
  dis_->calc(next.gray, current.gray, flow_bw);
  const cv::Mat w_fw = current.lr_weight.mul(gaussian_weight(round_trip_error(flow_fw, flow_bw), options_.sigma_fb));
  const cv::Mat w_bw = next.lr_weight.mul(gaussian_weight(round_trip_error(flow_bw, flow_fw), options_.sigma_fb));
  timings.emplace_back("flow", watch.elapsed_s());

  watch.restart();
  const cv::Size size = current.gray.size();
  const auto full = sequence.camera();
  const auto camera = full.scaled(static_cast<double>(size.width) / sequence.image_size().width,
                                  static_cast<double>(size.height) / sequence.image_size().height);
  const auto f64 = torch::dtype(torch::kFloat64);
  const auto intrinsics = camera.intrinsics(torch::kFloat64).unsqueeze(0);  // [1, 4]
  const auto baseline = torch::tensor({camera.baseline_m}, f64);             // [1]
  const auto dense = dense_correspondences(
      mat_to_tensor(current.disparity).to(torch::kFloat64).unsqueeze(0), mat_to_tensor(next.disparity).to(torch::kFloat64).unsqueeze(0),
      mat_to_tensor(flow_fw).to(torch::kFloat64).unsqueeze(0), mat_to_tensor(flow_bw).to(torch::kFloat64).unsqueeze(0),
      intrinsics, baseline, options_.min_disparity);
  const auto c_fw = mat_to_tensor(w_fw).to(torch::kFloat64).reshape({1, -1});  // [1, HW]
  const auto c_bw = mat_to_tensor(w_bw).to(torch::kFloat64).reshape({1, -1});
  FramePair out;
  out.forward = compact_direction(dense.forward.points, dense.forward.bearings, dense.forward.valid, c_fw, options_.max_points);
  out.backward = compact_direction(dense.backward.points, dense.backward.bearings, dense.backward.valid, c_bw,
                                   options_.max_points);
  out.camera = camera;
  out.weight_mass = 0.5 * ((c_fw * dense.forward.valid.to(torch::kFloat64)).mean().item<double>() +
                           (c_bw * dense.backward.valid.to(torch::kFloat64)).mean().item<double>());
  out.confidence = tensor_to_mat((c_fw * dense.forward.valid.to(torch::kFloat64)).view({size.height, size.width}));
  out.image = current.image;
  timings.emplace_back("correspondences", watch.elapsed_s());
  cached_ = std::move(next);
  return out;
}

}  // namespace sfvo::pipeline
