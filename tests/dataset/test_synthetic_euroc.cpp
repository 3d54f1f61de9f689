#include "sfvo/dataset/euroc.h"
#include "sfvo/dataset/samples.h"
#include "tests/dataset/synth_fixture.h"
#include "tests/support.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

using sfvo::dataset::EurocSequence;
namespace fs = std::filesystem;

namespace {

// Bilinear sample of a gray image at (x, y); false outside the interpolable area.
bool sample(const cv::Mat& image, double x, double y, double* value) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= image.cols || y0 + 1 >= image.rows) return false;
  const double ax = x - x0, ay = y - y0;
  auto at = [&](int yy, int xx) { return static_cast<double>(image.at<uint8_t>(yy, xx)); };
  *value = (1 - ay) * ((1 - ax) * at(y0, x0) + ax * at(y0, x0 + 1)) + ay * ((1 - ax) * at(y0 + 1, x0) + ax * at(y0 + 1, x0 + 1));
  return true;
}

}  // namespace

TEST_CASE("synthetic EuRoC disparity is fx b / z of the loader's rectified camera", "[dataset][synthetic][euroc]") {
  const auto& tiny = sfvo::test::tiny_euroc();
  const EurocSequence seq(tiny.root, "SYNTH_01");
  for (size_t i = 0; i < seq.size(); ++i) {
    const auto check = sfvo::test::check_ground_truth_disparity(seq, i);
    // The room is closed, so every ray hits; the PNG stores 1/256 px steps.
    CHECK(check.valid == check.total);
    CHECK(check.max_error <= 0.5 / 256.0 + 1e-4);
  }
}

TEST_CASE("synthetic EuRoC flow follows the rectified camera's ground-truth poses", "[dataset][synthetic][euroc]") {
  const auto& tiny = sfvo::test::tiny_euroc();
  const EurocSequence seq(tiny.root, "SYNTH_01");
  // Frame 0 precedes the motion capture (as in the real recordings): it has no pose to check with.
  REQUIRE_FALSE(seq.has_ground_truth(0));
  for (size_t i = 1; i + 1 < seq.size(); ++i) {
    const auto fw = sfvo::test::check_ground_truth_flow(seq, i, true);
    const auto bw = sfvo::test::check_ground_truth_flow(seq, i + 1, false);
    INFO("frame " << i << ": forward valid " << fw.valid << "/" << fw.total << ", max error " << fw.max_error);
    // A flow in the raw camera's frame, or one rectification rotation off, misses by pixels here.
    CHECK(fw.moving == 0);
    CHECK(bw.moving == 0);
    CHECK(fw.max_error < 0.75 / 64.0);
    CHECK(bw.max_error < 0.75 / 64.0);
    CHECK(fw.valid > fw.total * 9 / 10);
    CHECK(bw.valid > bw.total * 9 / 10);
  }
  CHECK_FALSE(seq.dense_ground_truth(0).flow_bw.has_value());
  CHECK_FALSE(seq.dense_ground_truth(seq.size() - 1).flow_fw.has_value());
}

TEST_CASE("synthetic EuRoC moving boxes carry their own flow", "[dataset][synthetic][euroc]") {
  const EurocSequence seq(sfvo::test::tiny_euroc(true).root, "SYNTH_01");
  long moving = 0;
  for (size_t i = 1; i + 1 < seq.size(); ++i) moving += sfvo::test::check_ground_truth_flow(seq, i, true).moving;
  CHECK(moving > 20);
}

TEST_CASE("synthetic EuRoC rectified images agree with their disparity and flow", "[dataset][synthetic][euroc]") {
  const EurocSequence seq(sfvo::test::tiny_euroc().root, "SYNTH_01");
  const auto frame = seq.frame(3);
  const auto next = seq.frame(4);
  const auto gt = seq.dense_ground_truth(3);
  // Warping with the ground truth against warping with a field one pixel off in x: the images
  // are remapped from distorted renders, so only sub-pixel agreement tells right from wrong.
  double stereo_err = 0, stereo_off = 0, flow_err = 0, flow_off = 0;
  long n_stereo = 0, n_flow = 0;
  for (int y = 4; y < frame.left.rows - 4; ++y) {
    for (int x = 4; x < frame.left.cols - 4; ++x) {
      const double l = frame.left.at<uint8_t>(y, x);
      const double d = gt.disparity->values.at<float>(y, x);
      double r = 0, r_off = 0;
      if (sample(frame.right, x - d, y, &r) && sample(frame.right, x - d + 1.0, y, &r_off)) {
        stereo_err += std::abs(l - r);
        stereo_off += std::abs(l - r_off);
        ++n_stereo;
      }
      if (!gt.flow_fw->valid.at<uint8_t>(y, x)) continue;
      const cv::Vec2f f = gt.flow_fw->values.at<cv::Vec2f>(y, x);
      double n = 0, n_off = 0;
      if (sample(next.left, x + f[0], y + f[1], &n) && sample(next.left, x + f[0] + 1.0, y + f[1], &n_off)) {
        flow_err += std::abs(l - n);
        flow_off += std::abs(l - n_off);
        ++n_flow;
      }
    }
  }
  REQUIRE(n_stereo > 5000);
  REQUIRE(n_flow > 5000);
  INFO("stereo " << stereo_err / n_stereo << " vs " << stereo_off / n_stereo << "; flow " << flow_err / n_flow << " vs "
                 << flow_off / n_flow);
  CHECK(stereo_err < 0.7 * stereo_off);
  CHECK(flow_err < 0.7 * flow_off);
}

TEST_CASE("synthetic EuRoC samples carry the dense ground truth at the sample size", "[dataset][synthetic][euroc]") {
  const auto seq = std::make_shared<EurocSequence>(sfvo::test::tiny_euroc().root, "SYNTH_01");
  sfvo::dataset::SampleOptions options;
  options.width = 96;
  options.height = 64;
  const sfvo::dataset::StereoPairDataset dataset({seq}, options);
  const auto sample = dataset.get(2, 0);
  REQUIRE(sample.disparity.defined());
  REQUIRE(sample.flow_fw.defined());
  REQUIRE(sample.flow_bw.defined());
  CHECK(sample.disparity.sizes() == torch::IntArrayRef({1, 64, 96}));
  // Disparity scales with the width: the mean at the sample size is 96/188 of the stored one.
  const auto gt = seq->dense_ground_truth(sample.index);
  const double stored_mean = cv::mean(gt.disparity->values)[0];
  CHECK(sample.disparity.mean().item<double>() == Approx(stored_mean * 96.0 / 188.0).epsilon(0.02));
}

TEST_CASE("EuRoC dense ground truth of another rectification is refused, naming the file", "[dataset][euroc][bad-input]") {
  const std::string root = sfvo::test::make_temp_dir("euroc_dense_bad");
  fs::copy(sfvo::test::tiny_euroc().root, root, fs::copy_options::recursive);
  const std::string yaml = root + "/SYNTH_01/mav0/dense_ground_truth/rectified_camera.yaml";
  const auto written = sfvo::dataset::read_dense_ground_truth_camera(yaml);
  const EurocSequence good(root, "SYNTH_01");
  CHECK(written.camera.fx == Approx(good.camera().fx).epsilon(1e-12));
  CHECK(written.camera.cy == Approx(good.camera().cy).epsilon(1e-12));

  auto shifted = written;
  shifted.camera.cx += 0.5;
  sfvo::dataset::write_dense_ground_truth_camera(yaml, shifted);
  CHECK_THROWS_WITH(EurocSequence(root, "SYNTH_01"),
                    Catch::Contains(yaml) && Catch::Contains("rectification of sensor.yaml") && Catch::Contains("188x120"));

  std::string text = sfvo::test::read_file(sfvo::test::tiny_euroc().root + "/SYNTH_01/mav0/dense_ground_truth/rectified_camera.yaml");
  text = text.substr(0, text.find("baseline_m"));
  std::ofstream(yaml) << text;
  CHECK_THROWS_WITH(EurocSequence(root, "SYNTH_01"), Catch::Contains(yaml) && Catch::Contains("baseline_m"));
  std::ofstream(yaml) << text << "baseline_m: -0.1\n";
  CHECK_THROWS_WITH(EurocSequence(root, "SYNTH_01"), Catch::Contains(yaml) && Catch::Contains("positive"));

  // Without the folder the sequence is a real recording's: no dense ground truth, no error.
  fs::remove_all(root + "/SYNTH_01/mav0/dense_ground_truth");
  const EurocSequence real(root, "SYNTH_01");
  CHECK_FALSE(real.dense_ground_truth(3).disparity.has_value());
  fs::remove_all(root);
}
