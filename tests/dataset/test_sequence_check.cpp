#include "sfvo/dataset/euroc.h"
#include "sfvo/dataset/kitti.h"
#include "sfvo/dataset/rig.h"
#include "sfvo/dataset/sequence_check.h"
#include "tests/dataset/opencv_doc_images.h"
#include "tests/dataset/synth_fixture.h"
#include "tests/support.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

using namespace sfvo::dataset;
using json = nlohmann::json;
using sfvo::test::opencv_doc_image;

namespace {

// Middlebury 2006: focal length 3740 px, baseline 160 mm.
json aloe_camera(double baseline_m = 0.160) {
  return {{"fx", 3740.0}, {"fy", 3740.0}, {"cx", 641.0}, {"cy", 555.0}, {"baseline_m", baseline_m}};
}

// A rectified rig of `frames` frames 0.1 s apart, each the given pair, written as PNGs into a new folder.
std::string make_pair_rig(const cv::Mat& left, const cv::Mat& right, const json& camera, int frames = 3,
                          const std::vector<double>& times_s = {}) {
  const std::string dir = sfvo::test::make_temp_dir("check_rig");
  std::ofstream left_list(dir + "/left.txt"), right_list(dir + "/right.txt");
  for (int i = 0; i < frames; ++i) {
    const std::string l = "l" + std::to_string(i) + ".png", r = "r" + std::to_string(i) + ".png";
    REQUIRE(cv::imwrite(dir + "/" + l, left));
    REQUIRE(cv::imwrite(dir + "/" + r, right));
    const double t = times_s.empty() ? 0.1 * i : times_s.at(static_cast<size_t>(i));
    left_list << t << " " << l << "\n";
    right_list << t << " " << r << "\n";
  }
  std::ofstream(dir + "/rig.json") << json{{"width", left.cols},
                                           {"height", left.rows},
                                           {"color", true},
                                           {"rectified", camera},
                                           {"left", {{"list", "left.txt"}}},
                                           {"right", {{"list", "right.txt"}}}}
                                          .dump(2);
  return dir;
}

bool any_contains(const std::vector<std::string>& lines, const std::string& text) {
  return std::any_of(lines.begin(), lines.end(), [&](const std::string& line) { return line.find(text) != std::string::npos; });
}

// Halves the Middlebury images (and so its disparities) to keep the test quick.
cv::Mat half(const cv::Mat& image) {
  cv::Mat result;
  cv::resize(image, result, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
  return result;
}

}  // namespace

TEST_CASE("a real pair passes the check, and swapped, shifted or millimetre rigs are named", "[dataset][check]") {
  const cv::Mat left = half(opencv_doc_image("aloeL.jpg")), right = half(opencv_doc_image("aloeR.jpg"));
  json camera = aloe_camera();
  camera["fx"] = camera["fy"] = 1870.0;
  camera["cx"] = 320.0;
  camera["cy"] = 277.0;

  SECTION("as it is") {
    const SequenceReport report = check_sequence(RigSequence(make_pair_rig(left, right, camera) + "/rig.json"));
    INFO(format_sequence_report(report));
    CHECK(report.ok());
    CHECK(report.images_read == 3);
    CHECK(report.stereo.pairs == 3);
    CHECK(report.stereo.median_abs_row_offset_px < 0.5);
    CHECK(report.stereo.median_depth_m > 1.0);
    CHECK(report.stereo.median_depth_m < 30.0);
    CHECK(report.median_frame_interval_s == Approx(0.1));
    // Without ground truth the sequence is still usable, for inference.
    CHECK(report.ground_truth_frames == 0);
    CHECK(any_contains(report.warnings, "no ground-truth poses"));
    CHECK(std::isnan(report.median_step_m));
    CHECK(to_json(report)["median_step_m"].is_null());
  }
  SECTION("left and right swapped") {
    const SequenceReport report = check_sequence(RigSequence(make_pair_rig(right, left, camera) + "/rig.json"));
    CHECK_FALSE(report.ok());
    CHECK(report.stereo.negative_disparity_fraction > 0.9);
    CHECK(any_contains(report.problems, "left and right look swapped"));
  }
  SECTION("the right image three rows lower (not rectified)") {
    cv::Mat shifted;
    const cv::Mat down = (cv::Mat_<double>(2, 3) << 1, 0, 0, 0, 1, 3);
    cv::warpAffine(right, shifted, down, right.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    const SequenceReport report = check_sequence(RigSequence(make_pair_rig(left, shifted, camera) + "/rig.json"));
    CHECK_FALSE(report.ok());
    CHECK(report.stereo.median_abs_row_offset_px == Approx(3.0).margin(0.5));
    CHECK(any_contains(report.problems, "not rectified"));
  }
  SECTION("the baseline written in millimetres") {
    camera["baseline_m"] = 160.0;
    const SequenceReport report = check_sequence(RigSequence(make_pair_rig(left, right, camera) + "/rig.json"));
    CHECK(report.ok());
    CHECK(report.stereo.median_depth_m > 2000.0);
    CHECK(any_contains(report.warnings, "is the baseline in metres?"));
  }
  SECTION("one folder named for both cameras") {
    const SequenceReport report = check_sequence(RigSequence(make_pair_rig(left, left, camera) + "/rig.json"));
    CHECK_FALSE(report.ok());
    CHECK(any_contains(report.problems, "frame 0: the left and right images are identical"));
  }
  SECTION("a gap in the timestamps") {
    const std::string dir = make_pair_rig(left, right, camera, 4, {0.0, 0.1, 0.2, 0.9});
    const SequenceReport report = check_sequence(RigSequence(dir + "/rig.json"));
    CHECK(report.ok());
    CHECK(report.max_frame_interval_s == Approx(0.7));
    CHECK(any_contains(report.warnings, "a gap of 0.700 s before frame 3"));
  }
}

TEST_CASE("the quick calibration check names a swapped rig and is silent on a good one", "[dataset][check]") {
  const cv::Mat left = half(opencv_doc_image("aloeL.jpg")), right = half(opencv_doc_image("aloeR.jpg"));
  json camera = aloe_camera();
  camera["fx"] = camera["fy"] = 1870.0;
  camera["cx"] = 320.0;
  camera["cy"] = 277.0;
  const CalibrationCheck good = check_stereo_calibration(RigSequence(make_pair_rig(left, right, camera) + "/rig.json"));
  CHECK(good.checked);
  CHECK(good.stereo.pairs == 3);
  CHECK(good.messages().empty());
  const CalibrationCheck swapped = check_stereo_calibration(RigSequence(make_pair_rig(right, left, camera) + "/rig.json"), 1);
  CHECK(swapped.stereo.pairs == 1);
  REQUIRE(swapped.messages().size() == 1);
  CHECK_THAT(swapped.messages()[0], Catch::StartsWith("left and right look swapped"));
  // A blank pair matches nothing: nothing to judge, so no warning for the user either.
  const cv::Mat blank(96, 160, CV_8UC3, cv::Scalar(90, 90, 90)), other(96, 160, CV_8UC3, cv::Scalar(91, 90, 90));
  const CalibrationCheck unjudged = check_stereo_calibration(RigSequence(make_pair_rig(blank, other, camera) + "/rig.json"));
  CHECK_FALSE(unjudged.checked);
  CHECK_FALSE(unjudged.warnings.empty());
  CHECK(unjudged.messages().empty());
}

TEST_CASE("an unreadable frame is a problem naming its file, and the check reads on", "[dataset][check][bad-input]") {
  const cv::Mat left = half(opencv_doc_image("aloeL.jpg")), right = half(opencv_doc_image("aloeR.jpg"));
  const std::string dir = make_pair_rig(left, right, aloe_camera(), 4);
  std::ofstream(dir + "/r1.png", std::ios::trunc) << "\x89PNG\r\n";
  SequenceCheckOptions options;
  options.stereo_probe_frames = 2;  // frames 0 and 3
  const SequenceReport report = check_sequence(RigSequence(dir + "/rig.json"), options);
  CHECK_FALSE(report.ok());
  CHECK(report.unreadable_frames == 1);
  CHECK(report.images_read == 3);
  REQUIRE(report.problems.size() == 1);
  CHECK_THAT(report.problems[0], Catch::StartsWith("frame 1: ") && Catch::Contains("r1.png"));
  CHECK(report.stereo.pairs == 2);
  // Every other frame, no stereo probes: the broken frame 1 is not read.
  options.image_stride = 2;
  options.stereo_probe_frames = 0;
  const SequenceReport strided = check_sequence(RigSequence(dir + "/rig.json"), options);
  CHECK(strided.ok());
  CHECK(strided.images_read == 2);
  CHECK(strided.stereo.pairs == 0);
  options.image_stride = 0;
  CHECK_THROWS_WITH(check_sequence(RigSequence(dir + "/rig.json"), options), Catch::Contains("image_stride"));
}

TEST_CASE("a rendered KITTI sequence passes, with its ground truth's motion", "[dataset][check]") {
  const auto& tiny = sfvo::test::tiny_kitti();
  const KittiSequence kitti(tiny.root, "00", KittiCamera::kGray);
  const SequenceReport report = check_sequence(kitti);
  INFO(format_sequence_report(report));
  CHECK(report.ok());
  CHECK(report.frames == 6);
  CHECK(report.images_read == 6);
  CHECK(report.ground_truth_frames == 6);
  CHECK(report.warnings.empty());
  double path_m = 0.0;
  std::vector<double> steps_m;
  for (size_t i = 1; i < tiny.result.T_w_c0.size(); ++i) {
    steps_m.push_back((tiny.result.T_w_c0[i].translation() - tiny.result.T_w_c0[i - 1].translation()).norm());
    path_m += steps_m.back();
  }
  CHECK(report.path_length_m == Approx(path_m).epsilon(1e-6));
  CHECK(report.max_step_m == Approx(*std::max_element(steps_m.begin(), steps_m.end())).epsilon(1e-6));
  CHECK(report.stereo.pairs == 6);
  CHECK(report.stereo.median_abs_row_offset_px < 0.5);
  CHECK(report.stereo.negative_disparity_fraction < 0.05);
}

TEST_CASE("a rendered EuRoC sequence, rectified by the loader, passes", "[dataset][check]") {
  const auto& tiny = sfvo::test::tiny_euroc();
  const SequenceReport report = check_sequence(EurocSequence(tiny.root, "SYNTH_01"));
  INFO(format_sequence_report(report));
  CHECK(report.ok());
  // The rendered ground truth, like the real one, starts a little after the first image.
  const EurocSequence euroc(tiny.root, "SYNTH_01");
  size_t covered = 0;
  for (size_t i = 0; i < euroc.size(); ++i) covered += euroc.has_ground_truth(i) ? 1 : 0;
  REQUIRE(covered < euroc.size());
  CHECK(report.ground_truth_frames == covered);
  CHECK(any_contains(report.warnings, "ground truth covers " + std::to_string(covered) + " of 8 frames"));
  CHECK(report.stereo.median_abs_row_offset_px < 0.5);
  CHECK(report.stereo.negative_disparity_fraction < 0.05);
}

TEST_CASE("checking sets reports a sequence that does not open and goes on", "[dataset][check][bad-input]") {
  const auto& tiny = sfvo::test::tiny_kitti();
  SequenceSet missing{"kitti", tiny.root, {"42"}, ""};
  SequenceSet present{"kitti-gray", tiny.root, {"00"}, ""};
  const std::vector<SequenceReport> reports = check_sequence_sets({missing, present});
  REQUIRE(reports.size() == 2);
  CHECK(reports[0].name == "kitti/42");
  CHECK_FALSE(reports[0].opened);
  REQUIRE(reports[0].problems.size() == 1);
  CHECK_THAT(reports[0].problems[0], Catch::StartsWith("does not open: ") && Catch::Contains("42"));
  CHECK(reports[1].ok());
  CHECK(to_json(reports[0])["ok"] == false);
  CHECK(format_sequence_report(reports[0]).find("kitti/42: NOT USABLE") == 0);
}

TEST_CASE("the example rig file in data/ opens as it is", "[dataset][check][rig]") {
  // Its images and ground truth, made up here: two frames 50 ms apart named by nanosecond timestamps.
  const std::string dir = sfvo::test::make_temp_dir("rig_example");
  std::filesystem::copy_file(SFVO_RIG_EXAMPLE, dir + "/rig.json");
  const cv::Mat left = opencv_doc_image("aloeL.jpg"), right = opencv_doc_image("aloeR.jpg");
  cv::Mat left_720, right_720;
  cv::resize(left, left_720, cv::Size(1280, 720));
  cv::resize(right, right_720, cv::Size(1280, 720));
  std::filesystem::create_directories(dir + "/left");
  std::filesystem::create_directories(dir + "/right");
  std::ofstream tum(dir + "/mocap_tum.txt");
  for (const int64_t ns : {1000000000LL, 1050000000LL}) {
    REQUIRE(cv::imwrite(dir + "/left/" + std::to_string(ns) + ".png", left_720));
    REQUIRE(cv::imwrite(dir + "/right/" + std::to_string(ns) + ".png", right_720));
    tum << ns * 1e-9 << " 0 0 " << (ns - 1000000000LL) * 1e-9 << " 0 0 0 1\n";
  }
  tum.close();
  const RigSequence rig(dir + "/rig.json");
  CHECK(rig.name() == "rig/lab_rig");
  REQUIRE(rig.size() == 2);
  CHECK(rig.image_size() == cv::Size(1280, 720));
  CHECK(rig.has_ground_truth(1));
  // The rectified baseline is the length of T_left_right's translation.
  CHECK(rig.camera().baseline_m == Approx(std::sqrt(0.1203 * 0.1203 + 0.0004 * 0.0004 + 0.0011 * 0.0011)).epsilon(1e-3));
  const SequenceReport report = check_sequence(rig);
  CHECK(report.images_read == 2);
  CHECK(report.ground_truth_frames == 2);
  CHECK(report.median_step_m == Approx(0.05).margin(1e-3));
}
