#include "sfvo/dataset/stereo_alignment.h"

#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

using namespace sfvo::dataset;

namespace {

// A real rectified stereo pair with ground-truth disparity (Middlebury 2006 "Aloe", full size, as
// Debian's opencv-doc ships it; the disparity PNG holds pixels at this size, 0 where unknown).
const std::string kOpencvData = "/usr/share/doc/opencv-doc/examples/data/";

cv::Mat read_image(const std::string& name, int flags = cv::IMREAD_COLOR) {
  cv::Mat image = cv::imread(kOpencvData + name, flags);
  REQUIRE_FALSE(image.empty());
  return image;
}

}  // namespace

TEST_CASE("features matched on a real rectified pair have its ground-truth disparity and no row offset",
          "[dataset][check]") {
  const cv::Mat left = read_image("aloeL.jpg"), right = read_image("aloeR.jpg");
  const cv::Mat disparity = read_image("aloeGT.png", cv::IMREAD_GRAYSCALE);
  const std::vector<StereoMatch> matches = match_stereo_features(left, right);
  std::vector<double> errors, row_offsets;
  for (const StereoMatch& match : matches) {
    row_offsets.push_back(std::abs(match.row_offset_px()));
    const uchar truth = disparity.at<uchar>(cvRound(match.left.y), cvRound(match.left.x));
    if (truth > 0) errors.push_back(std::abs(match.disparity_px() - truth));
  }
  REQUIRE(errors.size() > 300);
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  std::nth_element(row_offsets.begin(), row_offsets.begin() + row_offsets.size() / 2, row_offsets.end());
  CHECK(errors[errors.size() / 2] < 1.5);
  CHECK(row_offsets[row_offsets.size() / 2] < 0.5);

  const StereoAlignment alignment = summarise_stereo_matches(matches, 1, {3740.0, 3740.0, 641.0, 555.0, 0.16});
  // Repeated texture leaves a few wrong matches, of either sign.
  CHECK(alignment.negative_disparity_fraction < 0.1);
  // fx·b/δ with δ the median disparity (Middlebury crops its images, so this is not the scene's
  // true depth, but it is metres, not thousands).
  CHECK(alignment.median_depth_m == Approx(3740.0 * 0.16 / alignment.median_disparity_px));
  CHECK(alignment.median_depth_m > 1.0);
  CHECK(alignment.median_depth_m < 30.0);
}

TEST_CASE("swapped images give negative disparities", "[dataset][check]") {
  const std::vector<StereoMatch> matches = match_stereo_features(read_image("aloeR.jpg"), read_image("aloeL.jpg"));
  const StereoAlignment alignment = summarise_stereo_matches(matches, 1, {3740.0, 3740.0, 641.0, 555.0, 0.16});
  CHECK(alignment.matches > 300);
  CHECK(alignment.negative_disparity_fraction > 0.9);
}

TEST_CASE("no matches summarise to NaN figures, and bad images are refused", "[dataset][check][bad-input]") {
  const StereoAlignment none = summarise_stereo_matches({}, 1, {100.0, 100.0, 50.0, 50.0, 0.1});
  CHECK(none.matches == 0);
  CHECK(std::isnan(none.median_abs_row_offset_px));
  CHECK(std::isnan(none.median_depth_m));
  const cv::Mat blank(64, 64, CV_8UC1, cv::Scalar(128));
  CHECK(match_stereo_features(blank, blank).empty());
  CHECK_THROWS_WITH(match_stereo_features(blank, cv::Mat(32, 64, CV_8UC1)), Catch::Contains("64x64") && Catch::Contains("64x32"));
  CHECK_THROWS_AS(match_stereo_features(cv::Mat(64, 64, CV_32FC1), blank), std::invalid_argument);
}
