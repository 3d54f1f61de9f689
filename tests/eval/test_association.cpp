#include <catch2/catch.hpp>

#include "sfvo/core/error.h"
#include "sfvo/eval/association.h"

using sfvo::eval::associate;
using sfvo::eval::Trajectory;

namespace {

Trajectory timed(const std::vector<double>& stamps) {
  Trajectory trajectory;
  trajectory.timestamps_s = stamps;
  trajectory.T_w_c.assign(stamps.size(), Eigen::Isometry3d::Identity());
  return trajectory;
}

Trajectory untimed(std::size_t size) {
  Trajectory trajectory;
  trajectory.T_w_c.assign(size, Eigen::Isometry3d::Identity());
  return trajectory;
}

}  // namespace

TEST_CASE("association keeps the nearest stamp within max_diff for every pose of the shorter trajectory",
          "[eval][association]") {
  // The estimate is shorter: each of its stamps looks for the nearest ground-truth stamp.
  const Trajectory gt = timed({0.000, 0.005, 0.010, 0.020, 0.030, 1.000});
  const Trajectory est = timed({0.004, 0.0211, 0.5});
  const auto a = associate(gt, "gt", est, "est");
  REQUIRE(a.size() == 2);
  CHECK(a.by_timestamp);
  CHECK(a.gt_index == std::vector<std::size_t>{1, 3});
  CHECK(a.est_index == std::vector<std::size_t>{0, 1});
}

TEST_CASE("association walks the ground truth when the estimate is longer", "[eval][association]") {
  const Trajectory gt = timed({0.10, 0.20});
  const Trajectory est = timed({0.095, 0.099, 0.103, 0.198, 0.25});
  const auto a = associate(gt, "gt", est, "est");
  CHECK(a.gt_index == std::vector<std::size_t>{0, 1});
  CHECK(a.est_index == std::vector<std::size_t>{1, 3});
}

TEST_CASE("the time offset shifts the estimate's stamps before matching", "[eval][association]") {
  const Trajectory gt = timed({10.0, 10.1, 10.2});
  const Trajectory est = timed({0.0, 0.1, 0.2});
  sfvo::eval::AssociationOptions options;
  options.time_offset_s = 10.0;
  CHECK(associate(gt, "gt", est, "est", options).size() == 3);
  CHECK_THROWS_AS(associate(gt, "gt", est, "est"), sfvo::InputError);
}

TEST_CASE("no associable timestamps is an error naming the estimate", "[eval][association]") {
  const Trajectory gt = timed({0.0, 1.0});
  const Trajectory est = timed({0.5, 1.5});
  CHECK_THROWS_WITH(associate(gt, "gt.txt", est, "est.txt"),
                    Catch::StartsWith("est.txt: expected timestamps within 0.01 s of gt.txt"));
}

TEST_CASE("poses without timestamps pair by index and must be equally many", "[eval][association]") {
  const auto a = associate(untimed(3), "gt.txt", untimed(3), "est.txt");
  CHECK_FALSE(a.by_timestamp);
  CHECK(a.est_index == std::vector<std::size_t>{0, 1, 2});
  CHECK_THROWS_WITH(associate(untimed(3), "gt.txt", untimed(2), "est.txt"),
                    "est.txt: expected 3 poses, as many as gt.txt (without timestamps poses pair by index), got 2");
}
