#include "sfvo/core/error.h"
#include "sfvo/dataset/kitti.h"
#include "tests/support.h"

#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>

using namespace sfvo::dataset;
namespace fs = std::filesystem;

namespace {

const std::string kKittiData = SFVO_DATASET_TEST_DATA "/kitti";

// A KITTI root with sequence 00 made of the hand-written calib/times/poses and small images.
std::string make_kitti_root(const std::string& calib, const std::string& times, bool colour, bool gray,
                            int frames = 3) {
  const std::string root = sfvo::test::make_temp_dir("kitti_root");
  const fs::path seq = fs::path(root) / "sequences" / "00";
  for (const char* sub : {"image_0", "image_1", "image_2", "image_3"}) fs::create_directories(seq / sub);
  fs::create_directories(fs::path(root) / "poses");
  fs::copy_file(kKittiData + "/" + calib, seq / "calib.txt");
  fs::copy_file(kKittiData + "/" + times, seq / "times.txt");
  fs::copy_file(kKittiData + "/poses_00.txt", fs::path(root) / "poses" / "00.txt");
  cv::Mat gray_image(24, 40, CV_8UC1);
  cv::randu(gray_image, 0, 255);
  cv::Mat colour_image(24, 40, CV_8UC3);
  cv::randu(colour_image, 0, 255);
  for (int i = 0; i < frames; ++i) {
    char name[16];
    std::snprintf(name, sizeof(name), "%06d.png", i);
    if (gray) {
      cv::imwrite((seq / "image_0" / name).string(), gray_image);
      cv::imwrite((seq / "image_1" / name).string(), gray_image);
    }
    if (colour) {
      cv::imwrite((seq / "image_2" / name).string(), colour_image);
      cv::imwrite((seq / "image_3" / name).string(), colour_image);
    }
  }
  return root;
}

}  // namespace

TEST_CASE("KITTI calibration gives focal, principal point and baselines of both pairs", "[dataset][kitti]") {
  const KittiCalibration calib = read_kitti_calibration(kKittiData + "/calib_00.txt");
  REQUIRE(calib.Tr.has_value());
  CHECK((*calib.Tr)(2, 0) == Approx(9.999738645903e-01));
  const auto gray = calib.stereo(KittiCamera::kGray);
  CHECK(gray.fx == 718.856);
  CHECK(gray.cx == 607.1928);
  CHECK(gray.cy == 185.2157);
  CHECK(gray.baseline_m == Approx(386.1448 / 718.856).epsilon(1e-9));
  // P = K [I | t] with a non-zero t_z on the colour cameras: t_x = (P03 − cx·t_z) / fx.
  const double t2 = (45.38225 - 607.1928 * 3.779761e-3) / 718.856;
  const double t3 = (-337.2877 - 607.1928 * 4.915215e-3) / 718.856;
  const auto colour = calib.stereo(KittiCamera::kColor);
  CHECK(colour.baseline_m == Approx(t2 - t3).epsilon(1e-9));
  CHECK(colour.baseline_m == Approx(0.5333).margin(1e-3));
  const Eigen::Isometry3d T_c0_c2 = calib.T_c0_cam(2);
  CHECK(T_c0_c2.translation().x() == Approx(-t2).epsilon(1e-9));
  CHECK(T_c0_c2.translation().z() == Approx(-3.779761e-3).epsilon(1e-9));
}

TEST_CASE("KITTI gray sequence loads images, timestamps and cam0 poses", "[dataset][kitti]") {
  const std::string root = make_kitti_root("calib_00.txt", "times_00.txt", false, true);
  const KittiSequence seq(root, "00", KittiCamera::kGray);
  REQUIRE(seq.size() == 3);
  CHECK(seq.image_size() == cv::Size(40, 24));
  CHECK(seq.timestamp_ns(1) == 103735900);
  const auto frame = seq.frame(2);
  CHECK(frame.left.type() == CV_8UC1);
  REQUIRE(seq.has_ground_truth(2));
  CHECK(seq.T_w_c(2).translation().z() == Approx(1.716275));
  CHECK_FALSE(seq.dense_ground_truth(0).disparity.has_value());
}

TEST_CASE("KITTI colour poses are moved from cam0 to cam2 with the calibration", "[dataset][kitti]") {
  const std::string root = make_kitti_root("calib_00.txt", "times_00.txt", true, false);
  const KittiSequence seq(root, "00", KittiCamera::kColor);
  CHECK(seq.frame(0).left.type() == CV_8UC3);
  const auto T_w_c0 = read_kitti_poses(kKittiData + "/poses_00.txt");
  const Eigen::Isometry3d T_c0_c2 = seq.calibration().T_c0_cam(2);
  for (size_t i = 0; i < seq.size(); ++i) {
    CHECK((seq.T_w_c(i).matrix() - (T_w_c0[i] * T_c0_c2).matrix()).cwiseAbs().maxCoeff() < 1e-12);
  }
  // The relative motion of cam2 is cam0's conjugated by the offset, not cam0's own.
  const Eigen::Isometry3d rel2 = seq.T_w_c(1).inverse() * seq.T_w_c(0);
  const Eigen::Isometry3d rel0 = T_w_c0[1].inverse() * T_w_c0[0];
  CHECK((rel2.translation() - rel0.translation()).norm() > 1e-5);
  CHECK(rel2.translation().norm() == Approx(rel0.translation().norm()).epsilon(1e-3));
}

TEST_CASE("KITTI sequence without poses runs without ground truth", "[dataset][kitti]") {
  const std::string root = make_kitti_root("calib_00.txt", "times_00.txt", false, true);
  fs::remove(fs::path(root) / "poses" / "00.txt");
  const KittiSequence seq(root, "00", KittiCamera::kGray);
  CHECK_FALSE(seq.has_ground_truth(0));
  CHECK_THROWS_AS(seq.T_w_c(0), std::out_of_range);
}

TEST_CASE("KITTI bad input names the file and line", "[dataset][kitti][bad-input]") {
  SECTION("a calib line with too few numbers") {
    CHECK_THROWS_WITH(read_kitti_calibration(kKittiData + "/calib_short_line.txt"),
                      Catch::Contains("calib_short_line.txt:3: expected 12 numbers for P2, got 11"));
  }
  SECTION("NaN in a calib line") {
    CHECK_THROWS_WITH(read_kitti_calibration(kKittiData + "/calib_nan.txt"), Catch::Contains("calib_nan.txt:4:"));
  }
  SECTION("timestamps going backwards") {
    CHECK_THROWS_WITH(read_kitti_times(kKittiData + "/times_backwards.txt"),
                      Catch::Contains("times_backwards.txt:3: expected timestamps increasing"));
  }
  SECTION("a missing sequence folder") {
    const std::string root = sfvo::test::make_temp_dir("kitti_empty");
    CHECK_THROWS_WITH(KittiSequence(root, "05", KittiCamera::kGray),
                      Catch::Contains("sequences/05") && Catch::Contains("not found"));
  }
  SECTION("a missing frame") {
    const std::string root = make_kitti_root("calib_00.txt", "times_00.txt", false, true, 2);
    CHECK_THROWS_WITH(KittiSequence(root, "00", KittiCamera::kGray),
                      Catch::Contains("image_0/000002.png") && Catch::Contains("missing frame 2"));
  }
  SECTION("images of different sizes in one sequence") {
    const std::string root = make_kitti_root("calib_00.txt", "times_00.txt", false, true);
    cv::imwrite(root + "/sequences/00/image_1/000001.png", cv::Mat(30, 40, CV_8UC1, cv::Scalar(9)));
    const KittiSequence seq(root, "00", KittiCamera::kGray);
    CHECK_NOTHROW(seq.frame(0));
    CHECK_THROWS_WITH(seq.frame(1), Catch::Contains("image_1/000001.png") && Catch::Contains("40x24") &&
                                        Catch::Contains("got 40x30"));
  }
  SECTION("a poses file with a short line") {
    const std::string root = make_kitti_root("calib_00.txt", "times_00.txt", false, true);
    std::ofstream(root + "/poses/00.txt", std::ios::app) << "1 0 0\n";
    CHECK_THROWS_WITH(KittiSequence(root, "00", KittiCamera::kGray), Catch::Contains("poses/00.txt:4:"));
  }
}
