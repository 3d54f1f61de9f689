#include "sfvo/core/error.h"
#include "sfvo/dataset/gt_codecs.h"
#include "tests/support.h"

#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>

#include <fstream>

using namespace sfvo::dataset;

TEST_CASE("disparity PNG stores disparity times 256 with 0 for invalid", "[dataset][codecs]") {
  const std::string dir = sfvo::test::make_temp_dir("disp_png");
  cv::Mat disparity(2, 3, CV_32FC1);
  disparity.at<float>(0, 0) = 1.5f;
  disparity.at<float>(0, 1) = 100.25f;
  disparity.at<float>(0, 2) = 0.0f;
  disparity.at<float>(1, 0) = std::numeric_limits<float>::quiet_NaN();
  disparity.at<float>(1, 1) = 7.0f;
  disparity.at<float>(1, 2) = 3.0f;
  cv::Mat valid(2, 3, CV_8UC1, cv::Scalar(1));
  valid.at<uint8_t>(1, 2) = 0;
  write_disparity_png(dir + "/d.png", disparity, valid);
  const cv::Mat raw = cv::imread(dir + "/d.png", cv::IMREAD_UNCHANGED);
  REQUIRE(raw.type() == CV_16UC1);
  CHECK(raw.at<uint16_t>(0, 0) == 384);
  CHECK(raw.at<uint16_t>(0, 1) == 25664);
  CHECK(raw.at<uint16_t>(0, 2) == 0);
  CHECK(raw.at<uint16_t>(1, 0) == 0);
  CHECK(raw.at<uint16_t>(1, 2) == 0);
  const DenseField back = read_disparity_png(dir + "/d.png");
  CHECK(back.values.at<float>(0, 1) == 100.25f);
  CHECK(back.valid.at<uint8_t>(1, 1) == 1);
  CHECK(back.valid.at<uint8_t>(1, 2) == 0);
}

TEST_CASE("flow PNG stores u, v, valid in the R, G, B channels of a 16-bit PNG", "[dataset][codecs]") {
  const std::string dir = sfvo::test::make_temp_dir("flow_png");
  cv::Mat flow(1, 2, CV_32FC2);
  flow.at<cv::Vec2f>(0, 0) = cv::Vec2f(1.5f, -2.25f);
  flow.at<cv::Vec2f>(0, 1) = cv::Vec2f(600.0f, 0.0f);  // beyond the encoding's ±512 px: invalid
  write_flow_png(dir + "/f.png", flow, cv::Mat());
  const cv::Mat raw = cv::imread(dir + "/f.png", cv::IMREAD_UNCHANGED);
  REQUIRE(raw.type() == CV_16UC3);
  // OpenCV hands the channels over as B, G, R.
  CHECK(raw.at<cv::Vec3w>(0, 0)[2] == 32768 + 96);
  CHECK(raw.at<cv::Vec3w>(0, 0)[1] == 32768 - 144);
  CHECK(raw.at<cv::Vec3w>(0, 0)[0] == 1);
  CHECK(raw.at<cv::Vec3w>(0, 1)[0] == 0);
  const DenseField back = read_flow_png(dir + "/f.png");
  CHECK(back.values.at<cv::Vec2f>(0, 0)[0] == 1.5f);
  CHECK(back.values.at<cv::Vec2f>(0, 0)[1] == -2.25f);
  CHECK(back.valid.at<uint8_t>(0, 1) == 0);
}

TEST_CASE("depth round-trips through npy and PFM marks non-positive depth invalid", "[dataset][codecs]") {
  const std::string dir = sfvo::test::make_temp_dir("depth");
  cv::Mat depth(2, 2, CV_32FC1);
  depth.at<float>(0, 0) = 1.25f;
  depth.at<float>(0, 1) = 0.0f;
  depth.at<float>(1, 0) = 80.5f;
  depth.at<float>(1, 1) = 3.0f;
  write_depth_npy(dir + "/d.npy", depth);
  const DenseField a = read_depth(dir + "/d.npy");
  CHECK(a.values.at<float>(1, 0) == 80.5f);
  CHECK(a.valid.at<uint8_t>(0, 1) == 0);
  // A PFM stores rows bottom to top; a negative scale means little-endian.
  {
    std::ofstream out(dir + "/d.pfm", std::ios::binary);
    out << "Pf\n2 2\n-1.0\n";
    const float rows[4] = {80.5f, 3.0f, 1.25f, 0.0f};
    out.write(reinterpret_cast<const char*>(rows), sizeof(rows));
  }
  const DenseField b = read_depth(dir + "/d.pfm");
  CHECK(sfvo::test::max_abs_diff(torch::from_blob(b.values.data, {4}), torch::from_blob(depth.data, {4})) == 0.0);
}

TEST_CASE("ground-truth readers name the file they reject", "[dataset][codecs][bad-input]") {
  const std::string dir = sfvo::test::make_temp_dir("bad_gt");
  cv::imwrite(dir + "/eight_bit.png", cv::Mat(4, 4, CV_8UC1, cv::Scalar(3)));
  CHECK_THROWS_WITH(read_disparity_png(dir + "/eight_bit.png"), Catch::Contains(dir + "/eight_bit.png") &&
                                                                   Catch::Contains("16-bit"));
  CHECK_THROWS_AS(read_flow_png(dir + "/missing.png"), sfvo::InputError);
  {
    std::ofstream out(dir + "/short.pfm", std::ios::binary);
    out << "Pf\n4 4\n-1.0\n" << "abc";
  }
  CHECK_THROWS_WITH(read_depth(dir + "/short.pfm"), Catch::Contains("short.pfm") && Catch::Contains("truncated"));
}
