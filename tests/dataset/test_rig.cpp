#include "sfvo/core/error.h"
#include "sfvo/dataset/euroc.h"
#include "sfvo/dataset/kitti.h"
#include "sfvo/dataset/open_sequence.h"
#include "sfvo/dataset/rig.h"
#include "tests/dataset/synth_fixture.h"
#include "tests/support.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iomanip>

using namespace sfvo::dataset;
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

void write_json(const std::string& path, const json& j) { std::ofstream(path) << j.dump(2); }

// A raw rig over the synthetic EuRoC images: the calibration of its sensor.yaml files, image lists
// and the generator's cam0 trajectory as TUM ground truth.
std::string make_raw_rig(const EurocSequence& euroc, const std::string& mav0) {
  const std::string dir = sfvo::test::make_temp_dir("rig_raw");
  const auto& c0 = euroc.cam0().model;
  const auto& c1 = euroc.cam1().model;
  const Eigen::Matrix4d T = (euroc.cam0().T_BS.inverse() * euroc.cam1().T_BS).matrix();
  std::vector<double> T_rows;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) T_rows.push_back(T(r, c));
  }
  auto cam = [](const RawCameraModel& m) {
    return json{{"fx", m.fx}, {"fy", m.fy}, {"cx", m.cx}, {"cy", m.cy},
                {"distortion", {m.distortion[0], m.distortion[1], m.distortion[2], m.distortion[3]}}};
  };
  std::ofstream left(dir + "/left.txt"), right(dir + "/right.txt"), gt(dir + "/gt_tum.txt");
  left << "# timestamp_s path\n";
  left << std::setprecision(19);
  right << std::setprecision(19);
  gt << std::setprecision(17);
  const auto& tiny = sfvo::test::tiny_euroc();
  for (size_t i = 0; i < euroc.size(); ++i) {
    const int64_t ns = euroc.timestamp_ns(i);
    const std::string name = std::to_string(ns) + ".png";
    left << ns * 1e-9 << " " << mav0 << "/cam0/data/" << name << "\n";
    right << ns * 1e-9 << " " << mav0 << "/cam1/data/" << name << "\n";
    const Eigen::Isometry3d& P = tiny.result.T_w_c0[i];
    const Eigen::Quaterniond q(P.linear());
    gt << ns * 1e-9 << " " << P.translation().x() << " " << P.translation().y() << " " << P.translation().z() << " "
       << q.x() << " " << q.y() << " " << q.z() << " " << q.w() << "\n";
  }
  write_json(dir + "/rig.json", json{{"name", "vi_sensor"},
                                     {"width", c0.size.width},
                                     {"height", c0.size.height},
                                     {"raw", {{"left", cam(c0)}, {"right", cam(c1)}, {"T_left_right", T_rows}}},
                                     {"left", {{"list", "left.txt"}}},
                                     {"right", {{"list", "right.txt"}}},
                                     {"ground_truth", "gt_tum.txt"}});
  return dir;
}

}  // namespace

TEST_CASE("a raw rig is rectified like EuRoC and carries its TUM ground truth", "[dataset][rig]") {
  const auto& tiny = sfvo::test::tiny_euroc();
  const EurocSequence euroc(tiny.root, "SYNTH_01");
  const std::string dir = make_raw_rig(euroc, tiny.root + "/SYNTH_01/mav0");
  // Timestamps in seconds lose precision below ~100 ns at epoch 1.4e9 s: compare frame by frame.
  const auto rig = open_sequence("rig", "", "", dir + "/rig.json");
  REQUIRE(rig->size() == euroc.size());
  CHECK(rig->name() == "rig/vi_sensor");
  CHECK(rig->camera().fx == Approx(euroc.camera().fx).epsilon(1e-12));
  CHECK(rig->camera().baseline_m == Approx(euroc.camera().baseline_m).epsilon(1e-12));
  const auto a = rig->frame(3), b = euroc.frame(3);
  CHECK(cv::norm(a.left, b.left, cv::NORM_INF) == 0.0);
  CHECK(cv::norm(a.right, b.right, cv::NORM_INF) == 0.0);
  // The TUM poses are of the raw left camera; the rig reports the rectified one, as EuRoC does.
  for (size_t i = 1; i < rig->size(); ++i) {
    REQUIRE(rig->has_ground_truth(i));
    CHECK((rig->T_w_c(i).matrix() - euroc.T_w_c(i).matrix()).cwiseAbs().maxCoeff() < 2e-4);
  }
  // The folders the lists' images lie in are the dataset's too (sfvo_infer writes no overlay there).
  const auto sources = rig->source_paths();
  for (const std::string file : {"/rig.json", "/left.txt", "/right.txt", "/gt_tum.txt"})
    CHECK(std::count(sources.begin(), sources.end(), dir + file) == 1);
  const std::string mav0 = tiny.root + "/SYNTH_01/mav0";
  CHECK(std::count(sources.begin(), sources.end(), mav0 + "/cam0/data") == 1);
  CHECK(std::count(sources.begin(), sources.end(), mav0 + "/cam1/data") == 1);
  CHECK(sources.size() == 6);
}

TEST_CASE("a rectified rig reads image folders with a timestamps file", "[dataset][rig]") {
  const auto& tiny = sfvo::test::tiny_kitti();
  const KittiSequence kitti(tiny.root, "00", KittiCamera::kColor);
  const std::string dir = sfvo::test::make_temp_dir("rig_rect");
  const auto cam = kitti.camera();
  write_json(dir + "/rig.json",
             json{{"width", 160},
                  {"height", 96},
                  {"color", true},
                  {"rectified", {{"fx", cam.fx}, {"fy", cam.fy}, {"cx", cam.cx}, {"cy", cam.cy}, {"baseline_m", cam.baseline_m}}},
                  {"left", {{"folder", "sequences/00/image_2"}}},
                  {"right", {{"folder", "sequences/00/image_3"}}},
                  {"timestamps", "sequences/00/times.txt"}});
  const RigSequence rig(dir + "/rig.json", tiny.root, "kitti_as_rig");
  REQUIRE(rig.size() == kitti.size());
  CHECK(rig.timestamp_ns(2) == kitti.timestamp_ns(2));
  CHECK(cv::norm(rig.frame(2).left, kitti.frame(2).left, cv::NORM_INF) == 0.0);
  CHECK_FALSE(rig.has_ground_truth(0));
  const auto sources = rig.source_paths();
  CHECK(std::count(sources.begin(), sources.end(), dir + "/rig.json") == 1);
  CHECK(std::count(sources.begin(), sources.end(), tiny.root + "/sequences/00/times.txt") == 1);
}

TEST_CASE("rig bad input names the file and the key or line", "[dataset][rig][bad-input]") {
  const std::string dir = sfvo::test::make_temp_dir("rig_bad");
  json base{{"width", 160},
            {"height", 96},
            {"rectified", {{"fx", 100.0}, {"fy", 100.0}, {"cx", 80.0}, {"cy", 48.0}, {"baseline_m", 0.5}}},
            {"left", {{"list", "left.txt"}}},
            {"right", {{"list", "left.txt"}}}};
  std::ofstream(dir + "/left.txt") << "0.0 a.png\n0.1 b.png\n";
  std::ofstream(dir + "/a.png") << "x";
  SECTION("an unknown key") {
    json j = base;
    j["baseline"] = 0.5;
    write_json(dir + "/rig.json", j);
    CHECK_THROWS_WITH(RigSequence(dir + "/rig.json"), Catch::Contains("rig.json") && Catch::Contains("'baseline'") &&
                                                          Catch::Contains("rectified"));
  }
  SECTION("a listed image that is missing") {
    write_json(dir + "/rig.json", base);
    CHECK_THROWS_WITH(RigSequence(dir + "/rig.json"), Catch::Contains("left.txt:2: expected an existing image"));
  }
  SECTION("timestamps going backwards") {
    std::ofstream(dir + "/left.txt") << "0.2 a.png\n0.1 a.png\n";
    write_json(dir + "/rig.json", base);
    CHECK_THROWS_WITH(RigSequence(dir + "/rig.json"), Catch::Contains("left.txt:2: expected timestamps increasing"));
  }
  SECTION("a non-positive baseline") {
    json j = base;
    j["rectified"]["baseline_m"] = -0.5;
    write_json(dir + "/rig.json", j);
    CHECK_THROWS_WITH(RigSequence(dir + "/rig.json"), Catch::Contains("rig.json") && Catch::Contains("baseline_m"));
  }
  SECTION("a number beyond double's range") {
    std::ofstream(dir + "/rig.json") << "{\"width\": 1e999}";
    CHECK_THROWS_WITH(RigSequence(dir + "/rig.json"), Catch::Contains("rig.json") && Catch::Contains("valid JSON") &&
                                                          Catch::Contains("number overflow"));
  }
  SECTION("an unknown dataset kind") {
    CHECK_THROWS_WITH(open_sequence("tum", dir, "00"), Catch::Contains("expected one of kitti"));
  }
}
