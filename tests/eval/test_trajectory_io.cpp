#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>

#include "sfvo/core/error.h"
#include "sfvo/eval/trajectory_io.h"
#include "tests/support.h"

using sfvo::eval::read_trajectory;
using sfvo::eval::TrajectoryFormat;

namespace {

std::string write_text(const std::string& name, const std::string& text) {
  const std::string path = sfvo::test::make_temp_dir("traj_io") + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// The message of the InputError that reading `text` in `format` throws, with the temporary file's
// path shown as "FILE" ("" when nothing is thrown).
std::string read_error(const std::string& text, TrajectoryFormat format) {
  const std::string path = write_text("broken.txt", text);
  try {
    read_trajectory(path, format);
  } catch (const sfvo::InputError& error) {
    std::string message = error.what();
    if (message.rfind(path, 0) == 0) message.replace(0, path.size(), "FILE");
    return message;
  }
  return "";
}

}  // namespace

TEST_CASE("a TUM file reads with comments skipped and the quaternion in x y z w order", "[eval][io]") {
  const double h = std::sqrt(0.5);
  const std::string path = write_text("tum.txt",
                                      "# timestamp tx ty tz qx qy qz qw\n"
                                      "1.5 1 2 3 0 0 0 1\n"
                                      "\n"
                                      "1.6 4 5 6 0 0 " + std::to_string(h) + " " + std::to_string(h) + "\n");
  const auto trajectory = read_trajectory(path, TrajectoryFormat::kTum);
  REQUIRE(trajectory.size() == 2);
  CHECK(trajectory.timestamps_s[0] == 1.5);
  CHECK(trajectory.timestamps_s[1] == 1.6);
  CHECK(trajectory.position(1).isApprox(Eigen::Vector3d(4, 5, 6)));
  // 90 degrees about z: x goes to y.
  CHECK((trajectory.T_w_c[1].linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-6));
}

TEST_CASE("a EuRoC ground-truth csv reads w-first quaternions and nanosecond stamps", "[eval][io]") {
  const std::string path = write_text(
      "data.csv",
      "#timestamp [ns], p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
      "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
      "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n"
      "1403636579763555584,4.688319,-1.786938,0.783338,0,1,0,0,-0.027876,0.033207,0.800006,-0.003172,0.021267,"
      "0.078502,-0.025266,0.136696,0.075593\n"
      "1403636579768555520,4.688177,-1.786770,0.787350,0.5,0.5,0.5,0.5,-0.027396,0.032946,0.804020,-0.003172,"
      "0.021267,0.078502,-0.025266,0.136696,0.075593\n");
  const auto trajectory = read_trajectory(path, TrajectoryFormat::kEuroc);
  REQUIRE(trajectory.size() == 2);
  CHECK(trajectory.timestamps_s[0] == Approx(1403636579.763555584).margin(1e-6));
  CHECK(trajectory.position(0).isApprox(Eigen::Vector3d(4.688319, -1.786938, 0.783338)));
  // q = (w 0, x 1): 180 degrees about x, so y flips.
  CHECK((trajectory.T_w_c[0].linear() * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitY(), 1e-12));
  // q = (0.5, 0.5, 0.5, 0.5): 120 degrees about (1,1,1), x goes to y.
  CHECK((trajectory.T_w_c[1].linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
}

TEST_CASE("KITTI and TUM writers round-trip through the readers", "[eval][io]") {
  sfvo::eval::Trajectory trajectory;
  for (int i = 0; i < 5; ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(0.3 * i, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(1.25 * i, -0.5 * i, 100.0 + i);
    trajectory.T_w_c.push_back(T);
    trajectory.timestamps_s.push_back(1403636579.763555 + 0.05 * i);
  }
  const std::string dir = sfvo::test::make_temp_dir("traj_write");
  sfvo::eval::write_kitti_trajectory(dir + "/poses.txt", trajectory);
  sfvo::eval::write_tum_trajectory(dir + "/poses.tum", trajectory);
  const auto kitti = read_trajectory(dir + "/poses.txt", TrajectoryFormat::kKitti);
  const auto tum = read_trajectory(dir + "/poses.tum", TrajectoryFormat::kTum);
  REQUIRE(kitti.size() == 5);
  REQUIRE(tum.size() == 5);
  CHECK_FALSE(kitti.has_timestamps());
  for (std::size_t i = 0; i < 5; ++i) {
    CHECK((kitti.T_w_c[i].matrix() - trajectory.T_w_c[i].matrix()).cwiseAbs().maxCoeff() < 1e-7);
    CHECK((tum.T_w_c[i].matrix() - trajectory.T_w_c[i].matrix()).cwiseAbs().maxCoeff() < 1e-7);
    CHECK(tum.timestamps_s[i] == Approx(trajectory.timestamps_s[i]).margin(1e-8));
  }
}

TEST_CASE("a KITTI line with 11 numbers is an error naming the file and line", "[eval][io]") {
  const std::string message = read_error(
      "1 0 0 0 0 1 0 0 0 0 1 0\n"
      "1 0 0 0 0 1 0 0 0 0 1\n",
      TrajectoryFormat::kKitti);
  CHECK(message == "FILE:2: expected 12 numbers, got 11");
}

TEST_CASE("malformed and non-finite numbers are errors naming the line", "[eval][io]") {
  CHECK(read_error("0 0 0 0 0 0 0 1\n1 0 0 x 0 0 0 1\n", TrajectoryFormat::kTum) ==
        "FILE:2: expected a number, got 'x'");
  CHECK(read_error("0 0 0 nan 0 0 0 1\n", TrajectoryFormat::kTum) ==
        "FILE:1: expected a finite number, got 'nan'");
  CHECK(read_error("0 0 0 0 0 0 0 1e999\n", TrajectoryFormat::kTum) ==
        "FILE:1: expected a finite number, got '1e999'");
  CHECK(read_error("1,2,3\n", TrajectoryFormat::kEuroc) ==
        "FILE:1: expected at least 8 comma separated numbers, got 3");
}

TEST_CASE("a quaternion of zero norm is an error", "[eval][io]") {
  const std::string message = read_error("0 0 0 0 0 0 0 0\n", TrajectoryFormat::kTum);
  CHECK(message.rfind("FILE:1: expected a quaternion that can be normalised, got a quaternion of norm 0", 0) == 0);
}

TEST_CASE("timestamps that do not increase are an error", "[eval][io]") {
  const std::string message =
      read_error("# c\n2.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 0 1\n", TrajectoryFormat::kTum);
  CHECK(message == "FILE:3: expected a timestamp after 2 s, got 2 s");
}

TEST_CASE("a KITTI line whose rotation block is not a rotation is an error", "[eval][io]") {
  const std::string message = read_error("718.856 0 607.19 0 0 718.856 185.2 0 0 0 1 0\n", TrajectoryFormat::kKitti);
  CHECK(message.rfind("FILE:1: expected a rotation matrix in the first 3 columns", 0) == 0);
}

TEST_CASE("an empty file and a missing file are errors naming the file", "[eval][io]") {
  CHECK(read_error("# only a comment\n\n", TrajectoryFormat::kTum) ==
        "FILE: expected at least one pose in tum format, got none");
  CHECK_THROWS_WITH(read_trajectory("/nonexistent/poses.txt", TrajectoryFormat::kKitti),
                    "/nonexistent/poses.txt: cannot open for reading");
}
