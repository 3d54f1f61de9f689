#include <catch2/catch.hpp>
#include <torch/script.h>

#include <Eigen/Dense>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sfvo/eval/trajectory_io.h"
#include "tests/dataset/synth_fixture.h"
#include "tests/pipeline/sequence_fixture.h"
#include "tests/support.h"

namespace fs = std::filesystem;
using namespace sfvo;

namespace {

struct Run {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

Run run_infer(const std::string& arguments) {
  const std::string log = test::make_temp_dir("sfvo_infer_log") + "/out.txt";
  const std::string command = std::string("\"") + SFVO_INFER_BINARY + "\" --no-progress " + arguments + " > \"" + log + "\" 2>&1";
  const int status = std::system(command.c_str());
  Run r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.output = test::read_file(log);
  return r;
}

// A private copy of the tiny sequence that a test may break.
std::string copy_of_tiny_sequence() {
  const auto& data = test::synthetic_kitti(6, 160, 96, 7);
  const std::string root = test::make_temp_dir("sfvo_infer_broken");
  fs::copy(data.root, root, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  return root;
}

size_t count_lines(const std::string& path, bool skip_comments = true) {
  std::ifstream in(path);
  std::string line;
  size_t n = 0;
  while (std::getline(in, line)) n += !(line.empty() || (skip_comments && line[0] == '#'));
  return n;
}

std::string scripted_module(const std::string& name, bool with_version, int64_t version) {
  torch::jit::Module module("SfvoTest");
  if (with_version) module.register_attribute("sfvo_format_version", c10::IntType::get(), version);
  const std::string path = test::make_temp_dir("sfvo_infer_model") + "/" + name;
  module.save(path);
  return path;
}

}  // namespace

TEST_CASE("sfvo_infer gt mode writes the trajectory, timings, health, covariances and overlays", "[pipeline][infer]") {
  const auto& data = test::synthetic_kitti(6, 160, 96, 7);
  const std::string out = test::make_temp_dir("sfvo_infer_out");
  const auto r = run_infer("--correspondence gt --root " + data.root + " --sequence 00 --out " + out +
                           "/traj.txt --format tum --timing " + out + "/timing.csv --health " + out +
                           "/health.csv --covariance " + out + "/cov.txt --save-confidence " + out +
                           "/conf --save-ground-truth " + out + "/gt.txt");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, !Catch::Contains("warning"));
  const auto estimate = eval::read_trajectory(out + "/traj.txt", eval::TrajectoryFormat::kTum);
  const auto gt = eval::read_trajectory(out + "/gt.txt", eval::TrajectoryFormat::kTum);
  CHECK(estimate.size() == 6);
  REQUIRE(gt.size() == 6);
  CHECK((estimate.position(5) - gt.position(5)).norm() < 0.01);
  CHECK(count_lines(out + "/timing.csv") == 6);  // header + 5 frame pairs
  CHECK(count_lines(out + "/health.csv") == 6);
  {
    // The flow check's shares are a model's: gt mode leaves them nan.
    std::ifstream health(out + "/health.csv");
    std::string header, first;
    std::getline(health, header);
    std::getline(health, first);
    CHECK(header == "frame,solver_valid,healthy,correspondences,weight_mass,residual_px,warm_start_replaced,"
                    "flow_consistent_fw,flow_consistent_bw");
    CHECK_THAT(first, Catch::EndsWith(",nan,nan"));
  }
  CHECK(count_lines(out + "/cov.txt") == 5);
  std::ifstream cov(out + "/cov.txt");
  std::string line;
  std::getline(cov, line);  // comment
  std::getline(cov, line);
  std::istringstream fields(line);
  std::vector<double> values;
  for (double v; fields >> v;) values.push_back(v);
  REQUIRE(values.size() == 2 + 21);
  CHECK(values[1] == 1.0);  // valid
  // The 21 entries are the upper triangle, row by row, of a symmetric positive definite 6x6.
  Eigen::Matrix<double, 6, 6> covariance;
  for (int r = 0, k = 2; r < 6; ++r) {
    for (int c = r; c < 6; ++c, ++k) covariance(r, c) = covariance(c, r) = values[k];
  }
  INFO("covariance:\n" << covariance);
  CHECK(covariance.allFinite());
  CHECK(Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>>(covariance).eigenvalues().minCoeff() > 0.0);
  // An overlay is half frame t's left image and half the JET colour of its confidence; gt mode's
  // confidence is the 0/1 validity of each pixel's correspondence, so each pixel is one of two colours.
  const cv::Mat overlay = cv::imread(out + "/conf/000004.png", cv::IMREAD_COLOR);
  const cv::Mat left = cv::imread(data.root + "/sequences/00/image_2/000004.png", cv::IMREAD_COLOR);
  REQUIRE(!overlay.empty());
  REQUIRE(overlay.size() == left.size());
  cv::Mat levels(1, 2, CV_8U), jet;
  levels.at<uint8_t>(0) = 0;
  levels.at<uint8_t>(1) = 255;
  cv::applyColorMap(levels, jet, cv::COLORMAP_JET);
  int valid = 0, neither = 0;
  for (int y = 0; y < left.rows; ++y) {
    for (int x = 0; x < left.cols; ++x) {
      auto near_blend = [&](int level) {
        for (int c = 0; c < 3; ++c) {
          const double expected = 0.5 * left.at<cv::Vec3b>(y, x)[c] + 0.5 * jet.at<cv::Vec3b>(0, level)[c];
          if (std::abs(overlay.at<cv::Vec3b>(y, x)[c] - expected) > 1.0) return false;
        }
        return true;
      };
      if (near_blend(1)) {
        ++valid;
      } else if (!near_blend(0)) {
        ++neither;
      }
    }
  }
  CHECK(neither == 0);
  CHECK(valid > left.rows * left.cols / 2);  // most pixels of a forward-moving camera stay in view
  CHECK(fs::exists(out + "/conf/000000.png"));
}

TEST_CASE("sfvo_infer --min-weight-mass decides which frames keep the previous motion", "[pipeline][infer]") {
  const auto& data = test::synthetic_kitti(6, 160, 96, 7);
  const std::string out = test::make_temp_dir("sfvo_infer_mass");
  // Weight mass is a mean confidence, at most 1: above that no frame is healthy, and the trajectory
  // keeps the zero motion it starts with; 0 uses every valid solve.
  const auto none = run_infer("--correspondence gt --root " + data.root + " --sequence 00 --out " + out +
                              "/none.txt --min-weight-mass 1.5");
  INFO(none.output);
  REQUIRE(none.exit_code == 0);
  CHECK_THAT(none.output, Catch::Contains("0/5 frame pairs healthy"));
  CHECK_THAT(none.output, Catch::Contains("warning: no frame pair gave a usable motion"));
  const auto standing = eval::read_trajectory(out + "/none.txt", eval::TrajectoryFormat::kKitti);
  REQUIRE(standing.size() == 6);
  CHECK((standing.position(5) - standing.position(0)).norm() < 1e-9);
  const auto all = run_infer("--correspondence gt --root " + data.root + " --sequence 00 --out " + out +
                             "/all.txt --min-weight-mass 0");
  INFO(all.output);
  REQUIRE(all.exit_code == 0);
  CHECK_THAT(all.output, Catch::Contains("5/5 frame pairs healthy"));
  CHECK_THAT(all.output, !Catch::Contains("warning"));
  const auto negative = run_infer("--correspondence gt --root " + data.root + " --sequence 00 --out " + out +
                                  "/n.txt --min-weight-mass -1");
  CHECK(negative.exit_code == 2);
  CHECK_THAT(negative.output, Catch::Contains("min_weight_mass"));
}

TEST_CASE("sfvo_infer --cpu-threads runs with the threads asked for and refuses a negative count", "[pipeline][infer]") {
  const auto& data = test::synthetic_kitti(6, 160, 96, 7);
  const std::string out = test::make_temp_dir("sfvo_infer_threads");
  const auto one = run_infer("--correspondence gt --root " + data.root + " --sequence 00 --out " + out +
                             "/one.txt --cpu-threads 1");
  INFO(one.output);
  REQUIRE(one.exit_code == 0);
  const auto two = run_infer("--correspondence gt --root " + data.root + " --sequence 00 --out " + out +
                             "/two.txt --cpu-threads 2");
  REQUIRE(two.exit_code == 0);
  // The thread count changes how sums are split, not what the odometry computes.
  const auto a = eval::read_trajectory(out + "/one.txt", eval::TrajectoryFormat::kKitti);
  const auto b = eval::read_trajectory(out + "/two.txt", eval::TrajectoryFormat::kKitti);
  REQUIRE(a.size() == 6);
  REQUIRE(b.size() == 6);
  CHECK((a.position(5) - b.position(5)).norm() < 1e-6);
  CHECK((a.position(5) - a.position(0)).norm() > 1e-3);
  const auto negative = run_infer("--correspondence gt --root " + data.root + " --sequence 00 --out " + out +
                                  "/n.txt --cpu-threads -1");
  CHECK(negative.exit_code == 2);
  CHECK_THAT(negative.output, Catch::Contains("--cpu-threads"));
}

TEST_CASE("sfvo_infer warns before the run when left and right look swapped", "[pipeline][infer]") {
  const std::string root = copy_of_tiny_sequence();
  const std::string sequence = root + "/sequences/00/";
  for (const auto& [left, right] : {std::pair{"image_0", "image_1"}, std::pair{"image_2", "image_3"}}) {
    if (!fs::exists(sequence + left)) continue;
    fs::rename(sequence + left, sequence + "swap");
    fs::rename(sequence + right, sequence + left);
    fs::rename(sequence + "swap", sequence + right);
  }
  const std::string out = test::make_temp_dir("sfvo_infer_swapped");
  const auto r = run_infer("--correspondence classic --root " + root + " --sequence 00 --max-frames 3 --out " + out + "/traj.txt");
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("sfvo_infer: warning: left and right look swapped"));
}

TEST_CASE("sfvo_infer refuses to write over the dataset's own files or one output over another", "[pipeline][infer]") {
  const std::string root = copy_of_tiny_sequence();
  const std::string poses = root + "/poses/00.txt";
  const std::string before = test::read_file(poses);
  REQUIRE(!before.empty());
  const std::string base = "--correspondence gt --root " + root + " --sequence 00 --max-frames 3";
  const auto over_ground_truth = run_infer(base + " --out " + root + "/poses/../poses/00.txt");
  INFO(over_ground_truth.output);
  CHECK(over_ground_truth.exit_code == 2);
  CHECK_THAT(over_ground_truth.output, Catch::Contains("--out: expected a path that is not one of kitti/00's own, got " + poses));
  CHECK(test::read_file(poses) == before);
  const auto over_times = run_infer(base + " --out " + root + "/t.txt --health " + root + "/sequences/00/times.txt");
  CHECK(over_times.exit_code == 2);
  CHECK_THAT(over_times.output, Catch::Contains("--health: expected a path that is not one of kitti/00's own"));
  const auto twice = run_infer(base + " --out " + root + "/t.txt --save-ground-truth " + root + "/./t.txt");
  CHECK(twice.exit_code == 2);
  CHECK_THAT(twice.output, Catch::Contains("--save-ground-truth: expected another path than --out's, got the same"));
  CHECK(!fs::exists(root + "/t.txt"));
  // Overlays are named by frame index, as the images are: into the image folder they would replace them.
  const std::string image = root + "/sequences/00/image_2/000000.png";
  const std::string image_before = test::read_file(image);
  const auto over_images = run_infer(base + " --out " + root + "/t.txt --save-confidence " + root + "/sequences/00/image_2");
  CHECK(over_images.exit_code == 2);
  CHECK_THAT(over_images.output, Catch::Contains("--save-confidence: expected a path that is not one of kitti/00's own"));
  CHECK(test::read_file(image) == image_before);
}

TEST_CASE("sfvo_infer rejects a sequence that does not exist with exit code 2", "[pipeline][infer]") {
  const std::string root = test::make_temp_dir("sfvo_infer_empty");
  const auto r = run_infer("--correspondence classic --root " + root + " --sequence 42 --out " + root + "/t.txt");
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains(root + "/sequences/42"));
  CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
}

TEST_CASE("sfvo_infer names a missing frame with exit code 2", "[pipeline][infer]") {
  const std::string root = copy_of_tiny_sequence();
  fs::remove(root + "/sequences/00/image_2/000003.png");
  const auto r = run_infer("--correspondence classic --root " + root + " --sequence 00 --out " + root + "/t.txt");
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("image_2/000003.png"));
}

TEST_CASE("sfvo_infer leaves a complete trajectory of the frames before an unreadable one", "[pipeline][infer]") {
  const std::string root = copy_of_tiny_sequence();
  std::ofstream(root + "/sequences/00/image_2/000004.png") << "not a png";
  const auto r = run_infer("--correspondence gt --root " + root + " --sequence 00 --out " + root + "/t.txt");
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("image_2/000004.png"));
  CHECK_THAT(r.output, Catch::Contains("(the 4 poses before it are in " + root + "/t.txt)"));
  const auto written = eval::read_trajectory(root + "/t.txt", eval::TrajectoryFormat::kKitti);
  CHECK(written.size() == 4);  // frames 0..3
}

TEST_CASE("sfvo_infer rejects a model file that is not TorchScript", "[pipeline][infer]") {
  const std::string dir = test::make_temp_dir("sfvo_infer_model");
  std::ofstream(dir + "/model.pt") << "this is not a model";
  const auto r = run_infer("--model " + dir + "/model.pt --root " + dir + " --sequence 00 --out " + dir + "/t.txt");
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains(dir + "/model.pt") && Catch::Contains("TorchScript"));
  CHECK_FALSE(fs::exists(dir + "/t.txt"));
}

TEST_CASE("sfvo_infer rejects a TorchScript module without sfvo_format_version", "[pipeline][infer]") {
  const std::string model = scripted_module("other.pt", false, 0);
  const auto r = run_infer("--model " + model + " --root /nonexistent --sequence 00 --out /tmp/unused.txt");
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains(model) && Catch::Contains("not an SFVO model"));
}

TEST_CASE("sfvo_infer rejects an SFVO model of another format version", "[pipeline][infer]") {
  const std::string model = scripted_module("future.pt", true, 99);
  const auto r = run_infer("--model " + model + " --root /nonexistent --sequence 00 --out /tmp/unused.txt");
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains(model) && Catch::Contains("version 99"));
}

TEST_CASE("sfvo_infer names the attribute an incomplete SFVO model lacks", "[pipeline][infer]") {
  const std::string model = scripted_module("sfvo.pt", true, 1);
  const auto r = run_infer("--model " + model + " --root /nonexistent --sequence 00 --out /tmp/unused.txt");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains(model) && Catch::Contains("input_height"));
}

TEST_CASE("sfvo_infer usage errors exit with code 2", "[pipeline][infer]") {
  const auto& data = test::synthetic_kitti(6, 160, 96, 7);
  const auto no_model = run_infer("--root " + data.root + " --sequence 00 --out /tmp/unused.txt");
  CHECK(no_model.exit_code == 2);
  CHECK_THAT(no_model.output, Catch::Contains("--model"));
  const auto no_out = run_infer("--correspondence gt --root " + data.root + " --sequence 00");
  CHECK(no_out.exit_code == 2);
  CHECK_THAT(no_out.output, Catch::Contains("--out"));
  const auto bad_mode = run_infer("--correspondence magic --root " + data.root + " --out /tmp/unused.txt");
  CHECK(bad_mode.exit_code == 2);
  CHECK_THAT(bad_mode.output, Catch::Contains("magic"));
  const auto bad_format = run_infer("--correspondence gt --root " + data.root + " --sequence 00 --format euroc --out /tmp/u.txt");
  CHECK(bad_format.exit_code == 2);
  const auto graph_on_cpu = run_infer("--correspondence gt --cuda-graph --root " + data.root + " --sequence 00 --out /tmp/u.txt");
  CHECK(graph_on_cpu.exit_code == 2);
  CHECK_THAT(graph_on_cpu.output, Catch::Contains("--cuda-graph") && Catch::Contains("--device cuda"));
  const auto check_without_flow = run_infer("--correspondence gt --flow-consistency --root " + data.root +
                                            " --sequence 00 --out /tmp/u.txt");
  CHECK(check_without_flow.exit_code == 2);
  CHECK_THAT(check_without_flow.output, Catch::Contains("--flow-consistency: expected --correspondence model"));
  const auto negative_alpha = run_infer("--correspondence gt --flow-consistency-alpha1 -1 --root " + data.root +
                                        " --sequence 00 --out /tmp/u.txt");
  CHECK(negative_alpha.exit_code == 2);
  CHECK_THAT(negative_alpha.output, Catch::Contains("--flow-consistency-alpha1"));
  if (!torch::cuda::is_available()) {
    const auto cuda = run_infer("--correspondence gt --device cuda --root " + data.root + " --sequence 00 --out /tmp/u.txt");
    CHECK(cuda.exit_code == 2);
    CHECK_THAT(cuda.output, Catch::Contains("CUDA"));
  }
}

TEST_CASE("sfvo_infer gt mode on a sequence without dense ground truth names the sequence", "[pipeline][infer]") {
  const std::string root = copy_of_tiny_sequence();
  fs::remove_all(root + "/sequences/00/disp_2");
  const auto r = run_infer("--correspondence gt --root " + root + " --sequence 00 --out " + root + "/t.txt");
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("ground-truth disparity"));
}

TEST_CASE("sfvo_infer on EuRoC writes TUM by default and pairs the ground truth by timestamp", "[pipeline][infer]") {
  // Rendered as the real recordings are: the motion capture starts after the first image.
  const std::string root = test::tiny_euroc().root, sequence = " --dataset euroc --sequence SYNTH_01 --root " + root;

  const auto r = run_infer("--correspondence classic" + sequence + " --out " + root + "/t.txt --save-ground-truth " +
                           root + "/gt.txt");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto estimate = eval::read_trajectory(root + "/t.txt", eval::TrajectoryFormat::kTum);
  const auto truth = eval::read_trajectory(root + "/gt.txt", eval::TrajectoryFormat::kTum);
  REQUIRE(estimate.size() == 8);
  REQUIRE(truth.size() == 7);
  for (size_t i = 0; i < truth.size(); ++i) CHECK(truth.timestamps_s[i] == estimate.timestamps_s[i + 1]);

  const auto kitti = run_infer("--correspondence classic" + sequence + " --format kitti --out " + root +
                               "/k.txt --save-ground-truth " + root + "/gk.txt");
  INFO(kitti.output);
  CHECK(kitti.exit_code == 2);
  CHECK_THAT(kitti.output, Catch::Contains("gk.txt") && Catch::Contains("first: 0") && Catch::Contains("--format tum"));
  CHECK_FALSE(fs::exists(root + "/k.txt"));
}
