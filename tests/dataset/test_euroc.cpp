#include "sfvo/core/error.h"
#include "sfvo/dataset/euroc.h"
#include "sfvo/dataset/open_sequence.h"
#include "tests/dataset/synth_fixture.h"
#include "tests/support.h"

#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

using namespace sfvo::dataset;
namespace fs = std::filesystem;

namespace {

const std::string kEurocData = SFVO_DATASET_TEST_DATA "/euroc";

double rotation_angle(const Eigen::Matrix3d& R) {
  return std::acos(std::clamp((R.trace() - 1.0) / 2.0, -1.0, 1.0));
}

// Normalized cross-correlation of two 9x9 patches centred on (x0, y0) and (x1, y1).
double ncc(const cv::Mat& a, int x0, int y0, const cv::Mat& b, int x1, int y1) {
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  const int n = 81;
  for (int dy = -4; dy <= 4; ++dy) {
    for (int dx = -4; dx <= 4; ++dx) {
      const double va = a.at<uint8_t>(y0 + dy, x0 + dx), vb = b.at<uint8_t>(y1 + dy, x1 + dx);
      sa += va;
      sb += vb;
      saa += va * va;
      sbb += vb * vb;
      sab += va * vb;
    }
  }
  const double cov = sab - sa * sb / n, var_a = saa - sa * sa / n, var_b = sbb - sb * sb / n;
  return var_a > 1e-6 && var_b > 1e-6 ? cov / std::sqrt(var_a * var_b) : 0.0;
}

}  // namespace

TEST_CASE("EuRoC sensor.yaml in the real layout gives intrinsics, distortion and T_BS", "[dataset][euroc]") {
  const EurocCameraInfo info = read_euroc_sensor_yaml(kEurocData + "/sensor_cam0.yaml");
  CHECK(info.model.size == cv::Size(752, 480));
  CHECK(info.model.fx == 458.654);
  CHECK(info.model.cy == 248.375);
  CHECK(info.model.distortion[3] == 1.76187114e-05);
  CHECK(info.rate_hz == 20.0);
  CHECK(info.T_BS.translation().y() == -0.064676986768);
  CHECK(info.T_BS.linear()(1, 0) == Approx(0.999557249008).margin(1e-6));
  CHECK((info.T_BS.linear().transpose() * info.T_BS.linear() - Eigen::Matrix3d::Identity()).norm() < 1e-12);
}

TEST_CASE("EuRoC csv files with their headers and CRLF line ends parse", "[dataset][euroc]") {
  const std::string dir = sfvo::test::make_temp_dir("euroc_csv");
  fs::create_directories(dir + "/data");
  fs::copy_file(kEurocData + "/data.csv", dir + "/data.csv");
  for (const char* name : {"1403636579763555584.png", "1403636579813555584.png", "1403636579863555584.png"}) {
    cv::imwrite(dir + "/data/" + name, cv::Mat(4, 4, CV_8UC1, cv::Scalar(1)));
  }
  const auto images = read_euroc_image_list(dir + "/data.csv");
  REQUIRE(images.size() == 3);
  CHECK(images[1].timestamp_ns == 1403636579813555584);
  CHECK(images[1].path == dir + "/data/1403636579813555584.png");
  const auto gt = read_euroc_ground_truth(kEurocData + "/groundtruth.csv");
  REQUIRE(gt.size() == 3);
  CHECK(gt[1].timestamp_ns == 1403636579763555584);
  CHECK(gt[1].T_w_x.translation().z() == Approx(0.787350));
  // Quaternion w first: the rotation of q = (0.534640, -0.152990, -0.826976, -0.082863).
  const Eigen::Quaterniond q(0.534640, -0.152990, -0.826976, -0.082863);
  CHECK((gt[1].T_w_x.linear() - q.normalized().toRotationMatrix()).norm() < 1e-12);
}

TEST_CASE("EuRoC bad input names the file and line", "[dataset][euroc][bad-input]") {
  CHECK_THROWS_WITH(read_euroc_sensor_yaml(kEurocData + "/sensor_nan.yaml"),
                    Catch::Contains("sensor_nan.yaml:19: expected a finite number in intrinsics"));
  CHECK_THROWS_WITH(read_euroc_sensor_yaml(kEurocData + "/sensor_short.yaml"),
                    Catch::Contains("sensor_short.yaml:21: expected 4 numbers for distortion_coefficients, got 3"));
  const std::string dir = sfvo::test::make_temp_dir("euroc_bad");
  fs::create_directories(dir + "/data");
  fs::copy_file(kEurocData + "/data_backwards.csv", dir + "/data.csv");
  for (const char* name : {"1403636579763555584.png", "1403636579813555584.png", "1403636579863555584.png"}) {
    cv::imwrite(dir + "/data/" + name, cv::Mat(4, 4, CV_8UC1, cv::Scalar(1)));
  }
  CHECK_THROWS_WITH(read_euroc_image_list(dir + "/data.csv"),
                    Catch::Contains("data.csv:4: expected timestamps increasing"));
  fs::copy_file(kEurocData + "/data.csv", dir + "/data.csv", fs::copy_options::overwrite_existing);
  fs::remove(dir + "/data/1403636579813555584.png");
  CHECK_THROWS_WITH(read_euroc_image_list(dir + "/data.csv"),
                    Catch::Contains("data.csv:3: expected an existing image") && Catch::Contains("1403636579813555584.png"));
  CHECK_THROWS_WITH(EurocSequence(dir, "MH_01_easy"), Catch::Contains("MH_01_easy/mav0") && Catch::Contains("not found"));
}

TEST_CASE("EuRoC sensor.yaml of another shape names the file instead of escaping yaml-cpp", "[dataset][euroc][bad-input]") {
  // Both were found by fuzz/fuzz_text_inputs.cpp: yaml-cpp threw past the reader.
  std::ifstream real(kEurocData + "/sensor_cam0.yaml");
  const std::string text((std::istreambuf_iterator<char>(real)), std::istreambuf_iterator<char>());
  const std::string dir = sfvo::test::make_temp_dir("euroc_yaml_shape");
  auto with = [&](const std::string& from, const std::string& to) {
    const size_t at = text.find(from);
    REQUIRE(at != std::string::npos);
    const std::string path = dir + "/sensor.yaml";
    std::ofstream(path) << text.substr(0, at) + to + text.substr(at + from.size());
    return path;
  };
  // T_BS a number: a key lookup in a scalar.
  const std::string scalar = with("T_BS:\n  cols: 4\n  rows: 4\n  data:", "T_BS: 5\nT_BS_data:");
  CHECK_THROWS_WITH(read_euroc_sensor_yaml(scalar),
                    Catch::Contains("sensor.yaml:7: expected a map with a key 'data', got a scalar or list"));
  // rows a list: a conversion yaml-cpp refuses, reported with its line.
  const std::string list = with("rows: 4", "rows: [4]");
  CHECK_THROWS_WITH(read_euroc_sensor_yaml(list),
                    Catch::Contains("sensor.yaml:9: expected a sensor.yaml of the EuRoC layout, got bad conversion"));
}

TEST_CASE("EuRoC ground truth equals the camera trajectory the generator used", "[dataset][euroc][synthetic]") {
  const auto& tiny = sfvo::test::tiny_euroc();
  const auto seq = open_sequence("euroc", tiny.root, "SYNTH_01");
  REQUIRE(seq->size() == tiny.result.T_w_c0.size());
  const auto& euroc = dynamic_cast<const EurocSequence&>(*seq);
  // The motion capture starts after the first image: that frame is run but has no ground truth.
  CHECK_FALSE(seq->has_ground_truth(0));
  const Eigen::Isometry3d T_rect_raw = euroc.rectifier().T_raw_rect_left().inverse();
  for (size_t i = 1; i < seq->size(); ++i) {
    REQUIRE(seq->has_ground_truth(i));
    // The loader reports the rectified left camera; undo the rectification rotation to compare.
    const Eigen::Isometry3d T_w_c0 = seq->T_w_c(i) * T_rect_raw;
    const Eigen::Isometry3d& expected = tiny.result.T_w_c0[i];
    CHECK((T_w_c0.translation() - expected.translation()).norm() < 1e-4);
    CHECK(rotation_angle(T_w_c0.linear().transpose() * expected.linear()) < 1e-4);
  }
  // The generator's T_BS is not the identity, so skipping it would be caught.
  CHECK(euroc.cam0().T_BS.translation().norm() > 0.05);
  // What no output of a run may overwrite: the image lists, the calibration and the ground truth.
  const auto sources = seq->source_paths();
  const std::string mav0 = tiny.root + "/SYNTH_01/mav0/";
  for (const char* file : {"cam0/data.csv", "cam1/sensor.yaml", "state_groundtruth_estimate0/data.csv"}) {
    CHECK(std::count(sources.begin(), sources.end(), mav0 + file) == 1);
  }
}

TEST_CASE("EuRoC rectified geometry puts a 3D point on one row at disparity fx b / z", "[dataset][euroc]") {
  const auto& tiny = sfvo::test::tiny_euroc();
  const EurocSequence seq(tiny.root, "SYNTH_01");
  const auto& rect = seq.rectifier();
  const auto cam = seq.camera();
  const Eigen::Isometry3d T_c1_c0 = seq.cam1().T_BS.inverse() * seq.cam0().T_BS;
  CHECK(cam.baseline_m == Approx(T_c1_c0.translation().norm()).epsilon(1e-9));
  for (const Eigen::Vector3d& X_c0 : {Eigen::Vector3d(0.3, -0.2, 2.0), Eigen::Vector3d(-1.0, 0.5, 4.0)}) {
    const Eigen::Vector3d L = rect.R_rect_left() * X_c0;
    const Eigen::Vector3d R = rect.R_rect_right() * (T_c1_c0 * X_c0);
    CHECK(cam.fy * L.y() / L.z() == Approx(cam.fy * R.y() / R.z()).margin(1e-9));
    CHECK(cam.fx * (L.x() / L.z() - R.x() / R.z()) == Approx(cam.fx * cam.baseline_m / L.z()).epsilon(1e-9));
  }
}

TEST_CASE("EuRoC rectified images have row-aligned correspondences", "[dataset][euroc][synthetic]") {
  const auto& tiny = sfvo::test::tiny_euroc();
  const EurocSequence seq(tiny.root, "SYNTH_01");
  long matched = 0, on_row = 0;
  for (size_t f = 2; f < seq.size(); f += 3) {
    const auto frame = seq.frame(f);
    const cv::Mat& l = frame.left;
    const cv::Mat& r = frame.right;
    for (int y = 12; y < l.rows - 12; y += 6) {
      for (int x = 40; x < l.cols - 12; x += 6) {
        // Search disparities 0..30 and rows −3..3 for the best match of the left patch.
        double best = -1.0;
        int best_dy = 0;
        for (int dy = -3; dy <= 3; ++dy) {
          for (int d = 0; d <= 30 && x - d >= 5; ++d) {
            const double score = ncc(l, x, y, r, x - d, y + dy);
            if (score > best) {
              best = score;
              best_dy = dy;
            }
          }
        }
        if (best < 0.95) continue;
        ++matched;
        if (best_dy == 0) ++on_row;
      }
    }
  }
  INFO(on_row << " of " << matched << " confident matches on the same row");
  REQUIRE(matched > 50);
  CHECK(on_row > 0.9 * matched);
}

TEST_CASE("EuRoC images of another size than sensor.yaml name the file", "[dataset][euroc][bad-input]") {
  const std::string root = sfvo::test::make_temp_dir("euroc_sizes");
  fs::copy(sfvo::test::tiny_euroc().root, root, fs::copy_options::recursive);
  const EurocSequence seq(root, "SYNTH_01");
  const std::string victim = root + "/SYNTH_01/mav0/cam1/data/" + std::to_string(seq.timestamp_ns(4)) + ".png";
  cv::imwrite(victim, cv::Mat(60, 94, CV_8UC1, cv::Scalar(7)));
  CHECK_NOTHROW(seq.frame(3));
  CHECK_THROWS_WITH(seq.frame(4), Catch::Contains(victim) && Catch::Contains("188x120") && Catch::Contains("got 94x60"));
  fs::remove_all(root);
}
