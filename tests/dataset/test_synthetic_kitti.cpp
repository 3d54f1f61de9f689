#include "sfvo/dataset/image_io.h"
#include "sfvo/dataset/kitti.h"
#include "sfvo/dataset/open_sequence.h"
#include "tests/support.h"
#include "tests/dataset/synth_fixture.h"

#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <ctime>

using sfvo::dataset::KittiCamera;
using sfvo::dataset::KittiSequence;


TEST_CASE("synthetic KITTI disparity equals fx times baseline over depth", "[dataset][synthetic]") {
  const auto& tiny = sfvo::test::tiny_kitti();
  const KittiSequence seq(tiny.root, "00", KittiCamera::kColor);
  for (size_t i = 0; i < seq.size(); ++i) {
    const auto check = sfvo::test::check_ground_truth_disparity(seq, i);
    // Every ray hits a surface (the backdrop encloses the street); the PNG stores 1/256 px steps.
    CHECK(check.valid == check.total);
    CHECK(check.max_error <= 0.5 / 256.0 + 1e-4);
  }
}

TEST_CASE("synthetic KITTI flow files equal the flow from depth and the camera poses", "[dataset][synthetic]") {
  const auto& tiny = sfvo::test::tiny_kitti();
  const KittiSequence seq(tiny.root, "00", KittiCamera::kColor);
  for (size_t i = 0; i + 1 < seq.size(); ++i) {
    const sfvo::test::FlowCheck fw = sfvo::test::check_ground_truth_flow(seq, i, true);
    const sfvo::test::FlowCheck bw = sfvo::test::check_ground_truth_flow(seq, i + 1, false);
    INFO("frame " << i << ": forward valid " << fw.valid << "/" << fw.total << ", max error " << fw.max_error);
    // Static scene: every valid pixel follows the rigid flow up to the PNG's 1/64 px quantization.
    CHECK(fw.moving == 0);
    CHECK(bw.moving == 0);
    CHECK(fw.max_error < 0.75 / 64.0);
    CHECK(bw.max_error < 0.75 / 64.0);
    CHECK(fw.valid > fw.total / 2);
    CHECK(bw.valid > bw.total / 2);
  }
  const auto last = seq.dense_ground_truth(seq.size() - 1);
  CHECK_FALSE(last.flow_fw.has_value());
  CHECK(last.flow_bw.has_value());
}

TEST_CASE("synthetic KITTI moving objects carry their own flow", "[dataset][synthetic]") {
  const auto& tiny = sfvo::test::tiny_kitti(true);
  const KittiSequence seq(tiny.root, "00", KittiCamera::kColor);
  long moving = 0;
  for (size_t i = 0; i + 1 < seq.size(); ++i) moving += sfvo::test::check_ground_truth_flow(seq, i, true).moving;
  CHECK(moving > 20);
}

TEST_CASE("synthetic KITTI forward and backward flow are consistent where both are valid", "[dataset][synthetic]") {
  const auto& tiny = sfvo::test::tiny_kitti(true);
  const KittiSequence seq(tiny.root, "00", KittiCamera::kColor);
  const auto a = seq.dense_ground_truth(2);
  const auto b = seq.dense_ground_truth(3);
  long checked = 0, inconsistent = 0;
  for (int y = 0; y < a.flow_fw->values.rows; ++y) {
    for (int x = 0; x < a.flow_fw->values.cols; ++x) {
      if (!a.flow_fw->valid.at<uint8_t>(y, x)) continue;
      const cv::Vec2f f = a.flow_fw->values.at<cv::Vec2f>(y, x);
      const int xn = static_cast<int>(std::lround(x + f[0])), yn = static_cast<int>(std::lround(y + f[1]));
      if (xn < 0 || yn < 0 || xn >= a.flow_fw->values.cols || yn >= a.flow_fw->values.rows) continue;
      if (!b.flow_bw->valid.at<uint8_t>(yn, xn)) continue;
      const cv::Vec2f g = b.flow_bw->values.at<cv::Vec2f>(yn, xn);
      // Nearest-pixel lookup: the round trip is off by at most the rounding plus local flow change.
      ++checked;
      if (std::hypot(f[0] + g[0] + (xn - x - f[0]), f[1] + g[1] + (yn - y - f[1])) > 1.0) ++inconsistent;
    }
  }
  CHECK(checked > 1000);
  CHECK(inconsistent < checked / 50);
}

TEST_CASE("synthetic KITTI images agree with their disparity and flow", "[dataset][synthetic]") {
  const auto& tiny = sfvo::test::tiny_kitti();
  const KittiSequence seq(tiny.root, "00", KittiCamera::kColor);
  const auto frame = seq.frame(2);
  const auto next = seq.frame(3);
  const auto gt = seq.dense_ground_truth(2);
  cv::Mat left, right, left_next;
  cv::cvtColor(frame.left, left, cv::COLOR_BGR2GRAY);
  cv::cvtColor(frame.right, right, cv::COLOR_BGR2GRAY);
  cv::cvtColor(next.left, left_next, cv::COLOR_BGR2GRAY);
  // Photometric error of warping with the ground truth against a zero-motion baseline: a wrong sign
  // or a wrong camera offset in the generator makes the first as large as the second.
  double stereo_err = 0, stereo_zero = 0, flow_err = 0, flow_zero = 0;
  long n_stereo = 0, n_flow = 0;
  for (int y = 2; y < left.rows - 2; ++y) {
    for (int x = 2; x < left.cols - 2; ++x) {
      const float d = gt.disparity->values.at<float>(y, x);
      const int xr = static_cast<int>(std::lround(x - d));
      if (d > 1.0f && xr >= 0) {
        stereo_err += std::abs(left.at<uint8_t>(y, x) - right.at<uint8_t>(y, xr));
        stereo_zero += std::abs(left.at<uint8_t>(y, x) - right.at<uint8_t>(y, x));
        ++n_stereo;
      }
      if (gt.flow_fw->valid.at<uint8_t>(y, x)) {
        const cv::Vec2f f = gt.flow_fw->values.at<cv::Vec2f>(y, x);
        const int xn = static_cast<int>(std::lround(x + f[0])), yn = static_cast<int>(std::lround(y + f[1]));
        if (xn < 0 || yn < 0 || xn >= left.cols || yn >= left.rows || std::hypot(f[0], f[1]) < 1.0) continue;
        flow_err += std::abs(left.at<uint8_t>(y, x) - left_next.at<uint8_t>(yn, xn));
        flow_zero += std::abs(left.at<uint8_t>(y, x) - left_next.at<uint8_t>(y, x));
        ++n_flow;
      }
    }
  }
  REQUIRE(n_stereo > 1000);
  REQUIRE(n_flow > 1000);
  INFO("stereo " << stereo_err / n_stereo << " vs " << stereo_zero / n_stereo << "; flow " << flow_err / n_flow << " vs "
                 << flow_zero / n_flow);
  CHECK(stereo_err / n_stereo < 0.5 * stereo_zero / n_stereo);
  CHECK(flow_err / n_flow < 0.5 * flow_zero / n_flow);
}

TEST_CASE("synthetic KITTI poses are the generator's cam0 trajectory", "[dataset][synthetic]") {
  const auto& tiny = sfvo::test::tiny_kitti();
  const KittiSequence gray(tiny.root, "00", KittiCamera::kGray);
  REQUIRE(gray.size() == tiny.result.T_w_c0.size());
  for (size_t i = 0; i < gray.size(); ++i) {
    CHECK((gray.T_w_c(i).matrix() - tiny.result.T_w_c0[i].matrix()).cwiseAbs().maxCoeff() < 1e-9);
  }
  // The car drives forward along +z of cam0 at 6-11 m/s.
  const double step = (gray.T_w_c(1).translation() - gray.T_w_c(0).translation()).norm();
  CHECK(step > 0.5);
  CHECK(step < 1.2);
  CHECK(gray.T_w_c(1).translation().z() > 0.5);
}

TEST_CASE("open_sequence picks the gray KITTI pair when image_0 exists and colour on request", "[dataset][kitti]") {
  const auto& tiny = sfvo::test::tiny_kitti();
  const auto gray = sfvo::dataset::open_sequence("kitti", tiny.root, "00");
  const auto colour = sfvo::dataset::open_sequence("kitti-color", tiny.root, "00");
  CHECK(gray->frame(0).left.type() == CV_8UC1);
  CHECK(colour->frame(0).left.type() == CV_8UC3);
  CHECK_FALSE(gray->dense_ground_truth(0).disparity.has_value());
  CHECK(colour->dense_ground_truth(0).disparity.has_value());
  CHECK(gray->camera().baseline_m == Approx(0.537));
  CHECK(colour->camera().baseline_m == Approx(0.532));
}

TEST_CASE("sfvo_synth renders 640x192 KITTI frames fast enough for 100 in a minute on 2 cores", "[dataset][synthetic][slow]") {
  sfvo::dataset::synthetic::SynthOptions options;
  options.out_dir = sfvo::test::make_temp_dir("synth_speed");
  options.frames = 10;
  options.seed = 1;
  options.dynamic_objects = 2;
  options.threads = 1;
  const std::clock_t start = std::clock();
  const auto result = sfvo::dataset::synthetic::generate_sequence(options);
  const double cpu_s = static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC;
  std::printf("sfvo_synth: 10 KITTI frames at 640x192 with all ground truth: %.1f CPU-s\n", cpu_s);
  REQUIRE(result.times_s.size() == 10);
  // 100 frames within 60 s on 2 cores leaves 1.2 CPU-s per frame.
  CHECK(cpu_s / 10.0 < 1.2);
}
