#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "tests/support.h"

namespace {

struct Run {
  int exit_code;
  std::string output;
};

Run run_sfvo_eval(const std::string& arguments) {
  const std::string dir = sfvo::test::make_temp_dir("sfvo_eval");
  const std::string command = std::string(SFVO_EVAL_BINARY) + " " + arguments + " > " + dir + "/out.txt 2>&1";
  const int status = std::system(command.c_str());
  std::ifstream in(dir + "/out.txt");
  std::stringstream output;
  output << in.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output.str()};
}

}  // namespace

TEST_CASE("sfvo_eval writes the KITTI 00 metrics as JSON", "[eval][binary]") {
  const std::string dir = sfvo::test::make_temp_dir("sfvo_eval_json");
  const Run run = run_sfvo_eval("--gt " + sfvo::test::shared_path("fixtures/trajectories/KITTI_00_gt.txt") +
                                " --est " + sfvo::test::shared_path("fixtures/trajectories/KITTI_00_ORB.txt") +
                                " --format kitti --align sim3 --json " + dir + "/metrics.json --plot " + dir +
                                "/plot.png");
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  CHECK(run.output.find("Sim(3) Umeyama") != std::string::npos);
  std::ifstream in(dir + "/metrics.json");
  const nlohmann::json json = nlohmann::json::parse(in);
  CHECK(json["alignment"] == "sim3");
  CHECK(json["matched_poses"] == 4541);
  CHECK(json["ate_rmse"].get<double>() == Approx(0.937709074).epsilon(1e-6));
  CHECK(json["kitti_r_err_deg_per_100m"].get<double>() == Approx(0.253330235).epsilon(1e-6));
  CHECK(std::ifstream(dir + "/plot.png").good());
}

TEST_CASE("sfvo_eval exits with 2 and one line naming the file on bad input", "[eval][binary]") {
  const std::string dir = sfvo::test::make_temp_dir("sfvo_eval_bad");
  std::ofstream(dir + "/bad.txt") << "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n";
  const Run bad = run_sfvo_eval("--gt " + dir + "/bad.txt --est " + dir + "/bad.txt --format kitti");
  CHECK(bad.exit_code == 2);
  CHECK(bad.output == "sfvo_eval: " + dir + "/bad.txt:2: expected 12 numbers, got 11\n");

  const Run usage = run_sfvo_eval("--gt " + dir + "/bad.txt");
  CHECK(usage.exit_code == 2);
  const Run format = run_sfvo_eval("--gt a --est b --format csv");
  CHECK(format.exit_code == 2);
  CHECK(format.output == "sfvo_eval: --format: expected one of kitti, tum, euroc, got 'csv'\n");
}
