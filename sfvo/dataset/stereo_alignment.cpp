#include "sfvo/dataset/stereo_alignment.h"

#include "sfvo/core/median.h"

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace sfvo::dataset {
namespace {

cv::Mat gray(const cv::Mat& image) {
  if (image.type() == CV_8UC1) return image;
  cv::Mat result;
  cv::cvtColor(image, result, cv::COLOR_BGR2GRAY);
  return result;
}

}  // namespace

std::vector<StereoMatch> match_stereo_features(const cv::Mat& left, const cv::Mat& right) {
  auto usable = [](const cv::Mat& image) { return image.depth() == CV_8U && (image.channels() == 1 || image.channels() == 3); };
  if (!usable(left) || !usable(right) || left.size() != right.size()) {
    throw std::invalid_argument("match_stereo_features: expected two 8-bit gray or BGR images of one size, got " +
                                std::to_string(left.cols) + "x" + std::to_string(left.rows) + " with " +
                                std::to_string(left.channels()) + " channels and " + std::to_string(right.cols) +
                                "x" + std::to_string(right.rows) + " with " + std::to_string(right.channels()));
  }
  // Small images (KITTI at 1/4, EuRoC-like 188 px) need a smaller border and patch than ORB's 31.
  const int patch = std::clamp(std::min(left.cols, left.rows) / 8, 9, 31);
  cv::Ptr<cv::ORB> orb = cv::ORB::create(2000, 1.2f, 8, patch, 0, 2, cv::ORB::HARRIS_SCORE, patch);
  std::vector<cv::KeyPoint> keypoints_left, keypoints_right;
  cv::Mat descriptors_left, descriptors_right;
  orb->detectAndCompute(gray(left), cv::noArray(), keypoints_left, descriptors_left);
  orb->detectAndCompute(gray(right), cv::noArray(), keypoints_right, descriptors_right);
  std::vector<StereoMatch> matches;
  if (keypoints_left.size() < 2 || keypoints_right.size() < 2) return matches;

  cv::BFMatcher matcher(cv::NORM_HAMMING);
  std::vector<std::vector<cv::DMatch>> left_to_right, right_to_left;
  matcher.knnMatch(descriptors_left, descriptors_right, left_to_right, 2);
  matcher.knnMatch(descriptors_right, descriptors_left, right_to_left, 2);
  for (const auto& candidates : left_to_right) {
    if (candidates.size() < 2) continue;
    const cv::DMatch& best = candidates[0];
    if (best.distance > 0.8f * candidates[1].distance) continue;
    const auto& reverse = right_to_left[static_cast<size_t>(best.trainIdx)];
    if (reverse.empty() || reverse[0].trainIdx != best.queryIdx) continue;
    matches.push_back({keypoints_left[static_cast<size_t>(best.queryIdx)].pt,
                       keypoints_right[static_cast<size_t>(best.trainIdx)].pt});
  }
  return matches;
}

StereoAlignment summarise_stereo_matches(const std::vector<StereoMatch>& matches, size_t pairs,
                                         const StereoCamera& camera) {
  StereoAlignment alignment;
  alignment.pairs = pairs;
  alignment.matches = matches.size();
  if (matches.empty()) return alignment;
  std::vector<double> row_offsets, positive_disparities;
  size_t negative = 0, decided = 0;
  for (const StereoMatch& match : matches) {
    row_offsets.push_back(std::abs(match.row_offset_px()));
    const double disparity = match.disparity_px();
    if (disparity > 0.0) positive_disparities.push_back(disparity);
    // Points near infinity have disparities within matching noise of zero: they tell no order.
    if (std::abs(disparity) > 1.0) {
      ++decided;
      if (disparity < 0.0) ++negative;
    }
  }
  alignment.median_abs_row_offset_px = median(row_offsets);
  if (decided > 0) alignment.negative_disparity_fraction = static_cast<double>(negative) / static_cast<double>(decided);
  alignment.median_disparity_px = median(positive_disparities);
  if (std::isfinite(alignment.median_disparity_px) && alignment.median_disparity_px > 0.0) {
    alignment.median_depth_m = camera.fx * camera.baseline_m / alignment.median_disparity_px;
  }
  return alignment;
}

}  // namespace sfvo::dataset
