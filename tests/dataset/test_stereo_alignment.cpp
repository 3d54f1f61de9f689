#include "sfvo/core/median.h"
#include "sfvo/dataset/stereo_alignment.h"
#include "tests/dataset/opencv_doc_images.h"

#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <string>
#include <vector>

using namespace sfvo::dataset;
using sfvo::test::opencv_doc_image;

TEST_CASE("features matched on a real rectified pair have its ground-truth disparity and no row offset",
          "[dataset][check]") {
  const cv::Mat left = opencv_doc_image("aloeL.jpg"), right = opencv_doc_image("aloeR.jpg");
  const cv::Mat disparity = opencv_doc_image("aloeGT.png", cv::IMREAD_GRAYSCALE);
  const std::vector<StereoMatch> matches = match_stereo_features(left, right);
  std::vector<double> errors, row_offsets;
  for (const StereoMatch& match : matches) {
    row_offsets.push_back(std::abs(match.row_offset_px()));
    const uchar truth = disparity.at<uchar>(cvRound(match.left.y), cvRound(match.left.x));
    if (truth > 0) errors.push_back(std::abs(match.disparity_px() - truth));
  }
  REQUIRE(errors.size() > 300);
  CHECK(sfvo::median(errors) < 1.5);
  CHECK(sfvo::median(row_offsets) < 0.5);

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
  const std::vector<StereoMatch> matches = match_stereo_features(opencv_doc_image("aloeR.jpg"), opencv_doc_image("aloeL.jpg"));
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
