#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <limits>

#include "sfvo/dataset/open_sequence.h"
#include "sfvo/eval/trajectory_io.h"
#include "sfvo/eval/umeyama.h"
#include "sfvo/pipeline/classic_correspondences.h"
#include "sfvo/pipeline/ground_truth_correspondences.h"
#include "sfvo/pipeline/run_sequence.h"
#include "tests/pipeline/sequence_fixture.h"
#include "tests/support.h"

using namespace sfvo;
using namespace sfvo::pipeline;

namespace {

struct Errors {
  double max_m = 0.0;   // largest position error, no alignment (both start at the ground truth)
  double rmse_m = 0.0;  // ATE RMSE after SE(3) alignment
  double path_m = 0.0;  // ground-truth path length
  RunSummary summary;
};

Errors run_and_compare(const test::SyntheticKitti& data, std::unique_ptr<CorrespondenceSource> source,
                       PnpMode mode = PnpMode::kDecoupled) {
  const auto sequence = dataset::open_sequence("kitti", data.root, "00");
  OdometryOptions options;
  options.solver.mode = mode;
  Odometry odometry(options, std::move(source));
  RunOptions run;
  run.trajectory_path = test::make_temp_dir("sfvo_odometry") + "/traj.txt";
  run.progress = false;
  Errors e;
  e.summary = run_sequence(*sequence, odometry, run);
  const auto estimate = eval::read_trajectory(run.trajectory_path, eval::TrajectoryFormat::kKitti);
  REQUIRE(estimate.size() == sequence->size());
  eval::Trajectory gt;
  for (size_t i = 0; i < sequence->size(); ++i) gt.T_w_c.push_back(sequence->T_w_c(i));
  const auto aligned = eval::transformed(estimate, eval::align_positions(gt, estimate, eval::Alignment::kSe3));
  double sum2 = 0.0;
  for (size_t i = 0; i < gt.size(); ++i) {
    e.max_m = std::max(e.max_m, (estimate.position(i) - gt.position(i)).norm());
    sum2 += (aligned.position(i) - gt.position(i)).squaredNorm();
    if (i > 0) e.path_m += (gt.position(i) - gt.position(i - 1)).norm();
  }
  e.rmse_m = std::sqrt(sum2 / gt.size());
  return e;
}

}  // namespace

TEST_CASE("ground-truth correspondences track a synthetic sequence to under 1 cm over 30 frames with either solver", "[pipeline][gt]") {
  const auto& data = test::synthetic_kitti(31, 480, 144, 21);
  const auto e = run_and_compare(data, std::make_unique<GroundTruthCorrespondences>());
  INFO("max position error " << e.max_m << " m, ATE RMSE " << e.rmse_m << " m over " << e.path_m << " m; "
                             << to_string(e.summary));
  // Measured (480x144, seed 21): largest position error 36 µm over a 24.0 m path.
  CHECK(e.summary.healthy_frames == 30);
  CHECK(e.path_m > 20.0);
  CHECK(e.max_m < 0.01);
  // The coupled Gauss-Newton baseline on the same (rendered once per process) sequence.
  const auto coupled = run_and_compare(data, std::make_unique<GroundTruthCorrespondences>(), PnpMode::kCoupled);
  INFO("coupled: max position error " << coupled.max_m << " m; " << to_string(coupled.summary));
  CHECK(coupled.max_m < 0.01);
}

TEST_CASE("classic correspondences track a textured synthetic sequence with bounded error", "[pipeline][classic]") {
  const auto& data = test::synthetic_kitti(31, 480, 144, 21);
  const auto e = run_and_compare(data, std::make_unique<ClassicCorrespondences>());
  INFO("max position error " << e.max_m << " m, ATE RMSE " << e.rmse_m << " m over " << e.path_m << " m; "
                             << to_string(e.summary));
  // Measured (480x144, seed 21): ATE RMSE 0.048 m over a 24.0 m path (0.2 %), largest position
  // error 0.147 m (0.6 %).
  CHECK(e.summary.healthy_frames == 30);
  CHECK(e.path_m > 20.0);
  // Twice the measured errors (the bounds were 1 % and 2 % of the path, five times them).
  CHECK(e.rmse_m < 0.004 * e.path_m);
  CHECK(e.max_m < 0.012 * e.path_m);
}

namespace {

// Ground truth for the first pair, then nothing: the second frame pair has no correspondences.
class FailingAfterFirstPair : public CorrespondenceSource {
 public:
  std::string name() const override { return "failing"; }
  FramePair pair(const dataset::StereoSequence& sequence, size_t i, StageTimings& timings) override {
    FramePair p = gt_.pair(sequence, i, timings);
    if (i == 0) return p;
    auto empty = [](const Correspondences& c) {
      return Correspondences{c.points.narrow(1, 0, 0), c.bearings.narrow(1, 0, 0), c.rotation_weights.narrow(1, 0, 0), {}, {}};
    };
    p.forward = empty(p.forward);
    p.backward = empty(p.backward);
    p.weight_mass = 0.0;
    return p;
  }

 private:
  GroundTruthCorrespondences gt_;
};

}  // namespace

TEST_CASE("odometry keeps the previous motion for a frame pair without correspondences", "[pipeline][odometry]") {
  const auto& data = test::synthetic_kitti(6, 160, 96, 7);
  const auto sequence = dataset::open_sequence("kitti", data.root, "00");
  Odometry odometry(OdometryOptions{}, std::make_unique<FailingAfterFirstPair>());
  odometry.reset(0, sequence->T_w_c(0));
  const auto first = odometry.step(*sequence);
  REQUIRE(first.healthy);
  CHECK(first.covariance_valid);
  const auto second = odometry.step(*sequence);
  CHECK_FALSE(second.healthy);
  CHECK_FALSE(second.solver_valid);
  CHECK(second.correspondences == 0);
  CHECK(second.T_next_cur.isApprox(first.T_next_cur, 1e-12));
  CHECK(second.T_w_c.isApprox(first.T_w_c * first.T_next_cur.inverse(), 1e-12));
  CHECK(second.index == 2);
}

TEST_CASE("classic confidence down-weights correspondences that contradict the true motion", "[pipeline][classic]") {
  const auto& data = test::synthetic_kitti(6, 160, 96, 7);
  const auto sequence = dataset::open_sequence("kitti", data.root, "00");
  ClassicCorrespondences source;
  StageTimings timings;
  const auto pair = source.pair(*sequence, 1, timings);
  const Eigen::Isometry3d T_next_cur = sequence->T_w_c(2).inverse() * sequence->T_w_c(1);
  auto R = torch::empty({3, 3}, torch::kFloat64);
  auto t = torch::empty({3}, torch::kFloat64);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R[r][c] = T_next_cur.linear()(r, c);
    t[r] = T_next_cur.translation()(r);
  }
  // Angle between each forward bearing and the direction of R X + t under the true motion.
  const auto predicted = torch::matmul(pair.forward.points[0], R.t()) + t;  // [N, 3]
  const auto cosine = (predicted / predicted.norm(2, -1, true) * pair.forward.bearings[0]).sum(-1);
  const auto angle = torch::acos(cosine.clamp(-1.0, 1.0));  // [N]
  const auto w = pair.forward.rotation_weights[0];
  // Outliers: more than 5x the median error (mismatches of SGBM or DIS, occlusions).
  const auto outlier = (angle > 5.0 * angle.median()).to(torch::kFloat64);
  const double weighted = (outlier * w).sum().item<double>() / w.sum().item<double>();
  const double plain = outlier.mean().item<double>();
  INFO("outlier share at the true motion: confidence-weighted " << weighted << ", unweighted " << plain << " of "
                                                                 << angle.size(0) << " points");
  REQUIRE(angle.size(0) > 1000);
  // Measured: 0.38 % weighted against 1.47 % unweighted; weight mass 0.17 (160x96).
  CHECK(weighted < 0.5 * plain);
  CHECK(pair.weight_mass > 0.1);
  CHECK(pair.weight_mass < 1.0);
}

namespace {

// Ground truth for the first pair, then NaN confidence, as a model with damaged weights gives.
class NanWeightsAfterFirstPair : public CorrespondenceSource {
 public:
  std::string name() const override { return "nan-weights"; }
  FramePair pair(const dataset::StereoSequence& sequence, size_t i, StageTimings& timings) override {
    FramePair p = gt_.pair(sequence, i, timings);
    if (i == 0) return p;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    p.forward.rotation_weights = torch::full_like(p.forward.rotation_weights, nan);
    p.backward.rotation_weights = torch::full_like(p.backward.rotation_weights, nan);
    p.weight_mass = nan;
    return p;
  }

 private:
  GroundTruthCorrespondences gt_;
};

}  // namespace

TEST_CASE("a run whose network gives NaN weights keeps finite poses and counts those pairs", "[pipeline][odometry]") {
  const auto& data = test::synthetic_kitti(6, 160, 96, 7);
  const auto sequence = dataset::open_sequence("kitti", data.root, "00");
  Odometry odometry(OdometryOptions{}, std::make_unique<NanWeightsAfterFirstPair>());
  RunOptions run;
  run.trajectory_path = test::make_temp_dir("sfvo_odometry_nan") + "/traj.txt";
  run.progress = false;
  const auto summary = run_sequence(*sequence, odometry, run);
  INFO(to_string(summary));
  CHECK(summary.frames == 6);
  CHECK(summary.healthy_frames == 1);
  CHECK(summary.nonfinite_weight_frames == 4);
  // The mean is the first pair's mass alone (ground truth: the valid share, near 1), not NaN.
  CHECK(summary.mean_weight_mass > 0.5);
  CHECK(summary.mean_weight_mass <= 1.0);
  CHECK_THAT(to_string(summary), Catch::Contains("4 pairs with non-finite weights"));
  const auto estimate = eval::read_trajectory(run.trajectory_path, eval::TrajectoryFormat::kKitti);
  REQUIRE(estimate.size() == 6);
  for (size_t i = 0; i < estimate.size(); ++i) CHECK(estimate.T_w_c[i].matrix().allFinite());
  // Unhealthy pairs keep the first pair's motion, so every step has its length.
  const double step_m = (estimate.position(1) - estimate.position(0)).norm();
  CHECK(step_m > 0.05);
  for (size_t i = 2; i < estimate.size(); ++i) {
    CHECK((estimate.position(i) - estimate.position(i - 1)).norm() == Approx(step_m).epsilon(1e-9));
  }
}

TEST_CASE("the after-first-pair hook runs once, with the first pair's pose in place", "[pipeline][odometry]") {
  const auto& data = test::synthetic_kitti(6, 160, 96, 7);
  const auto sequence = dataset::open_sequence("kitti", data.root, "00");
  Odometry odometry(OdometryOptions{}, std::make_unique<GroundTruthCorrespondences>());
  RunOptions run;
  run.trajectory_path = test::make_temp_dir("sfvo_odometry_hook") + "/traj.txt";
  run.progress = false;
  int calls = 0;
  Eigen::Vector3d position_at_call = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  run.after_first_pair = [&] {
    ++calls;
    position_at_call = odometry.pose().translation();
  };
  run_sequence(*sequence, odometry, run);
  CHECK(calls == 1);
  const auto estimate = eval::read_trajectory(run.trajectory_path, eval::TrajectoryFormat::kKitti);
  REQUIRE(estimate.size() == 6);
  INFO("at the call " << position_at_call.transpose() << ", frame 1 " << estimate.position(1).transpose());
  CHECK((estimate.position(1) - estimate.position(0)).norm() > 0.05);  // frame 1 is not frame 0
  CHECK((position_at_call - estimate.position(1)).norm() < 1e-6);
}

namespace {

// A sequence whose first frame has no ground truth, as in EuRoC (the motion capture starts after
// the cameras).
class FirstFrameWithoutGroundTruth : public dataset::StereoSequence {
 public:
  explicit FirstFrameWithoutGroundTruth(std::unique_ptr<dataset::StereoSequence> inner) : inner_(std::move(inner)) {}
  std::string name() const override { return inner_->name(); }
  size_t size() const override { return inner_->size(); }
  dataset::StereoFrame frame(size_t i) const override { return inner_->frame(i); }
  StereoCamera camera() const override { return inner_->camera(); }
  cv::Size image_size() const override { return inner_->image_size(); }
  int64_t timestamp_ns(size_t i) const override { return inner_->timestamp_ns(i); }
  bool has_ground_truth(size_t i) const override { return i > 0 && inner_->has_ground_truth(i); }
  Eigen::Isometry3d T_w_c(size_t i) const override { return inner_->T_w_c(i); }
  dataset::DenseGroundTruth dense_ground_truth(size_t i, unsigned fields) const override {
    return inner_->dense_ground_truth(i, fields);
  }

 private:
  std::unique_ptr<dataset::StereoSequence> inner_;
};

}  // namespace

TEST_CASE("ground truth with a frame missing is refused in KITTI format and paired by time in TUM", "[pipeline][odometry]") {
  const auto& data = test::synthetic_kitti(6, 160, 96, 7);
  FirstFrameWithoutGroundTruth sequence(dataset::open_sequence("kitti-color", data.root, "00"));
  const std::string dir = test::make_temp_dir("sfvo_odometry_gt_gap");
  RunOptions run;
  run.trajectory_path = dir + "/traj.txt";
  run.ground_truth_path = dir + "/gt.txt";
  run.progress = false;
  {
    Odometry odometry(OdometryOptions{}, std::make_unique<GroundTruthCorrespondences>());
    // Written by line, the five poses would pair with estimates 0-4 instead of 1-5.
    CHECK_THROWS_WITH(run_sequence(sequence, odometry, run),
                      Catch::Contains(dir + "/gt.txt") && Catch::Contains("none for 1 of 6 frames (first: 0)") &&
                          Catch::Contains("--format tum"));
    CHECK_FALSE(std::filesystem::exists(run.trajectory_path));
  }
  run.format = eval::TrajectoryFormat::kTum;
  Odometry odometry(OdometryOptions{}, std::make_unique<GroundTruthCorrespondences>());
  run_sequence(sequence, odometry, run);
  const auto estimate = eval::read_trajectory(run.trajectory_path, eval::TrajectoryFormat::kTum);
  const auto gt = eval::read_trajectory(run.ground_truth_path, eval::TrajectoryFormat::kTum);
  REQUIRE(estimate.size() == 6);
  REQUIRE(gt.size() == 5);
  for (size_t i = 0; i < gt.size(); ++i) CHECK(gt.timestamps_s[i] == estimate.timestamps_s[i + 1]);
}

TEST_CASE("saving the ground truth of a sequence that has none is refused before the run", "[pipeline][odometry]") {
  const auto& data = test::synthetic_kitti(6, 160, 96, 7);
  const std::string root = test::make_temp_dir("sfvo_odometry_no_gt");
  std::filesystem::copy(data.root, root, std::filesystem::copy_options::recursive);
  std::filesystem::remove_all(root + "/poses");
  const auto sequence = dataset::open_sequence("kitti-color", root, "00");
  REQUIRE_FALSE(sequence->has_ground_truth(0));
  RunOptions run;
  run.trajectory_path = root + "/traj.txt";
  run.ground_truth_path = root + "/gt.txt";
  run.format = eval::TrajectoryFormat::kTum;
  run.progress = false;
  Odometry odometry(OdometryOptions{}, std::make_unique<GroundTruthCorrespondences>());
  CHECK_THROWS_WITH(run_sequence(*sequence, odometry, run),
                    Catch::Contains(root + "/gt.txt") && Catch::Contains("got none in"));
}

namespace {

// Ground-truth correspondences, and from the second pair on a solution of its own 20 degrees off
// in yaw: what a model returns when its warm-started solve ends in the wrong basin.
class TrappedSolve : public CorrespondenceSource {
 public:
  explicit TrappedSolve(bool solve_wrong) : solve_wrong_(solve_wrong) {}
  std::string name() const override { return "trapped"; }
  FramePair pair(const dataset::StereoSequence& sequence, size_t i, StageTimings& timings) override {
    FramePair p = gt_.pair(sequence, i, timings);
    if (i == 0) return p;
    Eigen::Isometry3d T = sequence.T_w_c(i + 1).inverse() * sequence.T_w_c(i);
    if (solve_wrong_) T.linear() = Eigen::AngleAxisd(20.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()) * T.linear();
    const auto dtype = p.forward.points.scalar_type();
    p.R_next_cur = torch::empty({1, 3, 3}, torch::kFloat64);
    p.t_next_cur = torch::empty({1, 3}, torch::kFloat64);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) p.R_next_cur[0][r][c] = T.linear()(r, c);
      p.t_next_cur[0][r] = T.translation()(r);
    }
    p.R_next_cur = p.R_next_cur.to(dtype);
    p.t_next_cur = p.t_next_cur.to(dtype);
    p.solution_valid = true;
    return p;
  }

 private:
  bool solve_wrong_;
  GroundTruthCorrespondences gt_;
};

double rotation_error_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180.0 / M_PI;
}

}  // namespace

TEST_CASE("odometry replaces a warm-started solution that a solve from the identity beats", "[pipeline][odometry]") {
  const auto& data = test::synthetic_kitti(6, 160, 96, 7);
  const auto sequence = dataset::open_sequence("kitti", data.root, "00");
  const Eigen::Isometry3d truth = sequence->T_w_c(2).inverse() * sequence->T_w_c(1);
  auto second_step = [&](bool check, bool solve_wrong) {
    OdometryOptions options;
    options.check_warm_start = check;
    Odometry odometry(options, std::make_unique<TrappedSolve>(solve_wrong));
    odometry.reset(0, sequence->T_w_c(0));
    const auto first = odometry.step(*sequence);  // warm start: the identity, so nothing to check
    REQUIRE(first.healthy);
    CHECK_FALSE(first.warm_start_replaced);
    return odometry.step(*sequence);
  };
  SECTION("a wrong solution is replaced by the identity's, which is right") {
    const auto r = second_step(true, true);
    CHECK(r.healthy);
    CHECK(r.warm_start_replaced);
    CHECK(rotation_error_deg(r.T_next_cur, truth) < 0.01);
    CHECK((r.T_next_cur.translation() - truth.translation()).norm() < 1e-3);
  }
  SECTION("without the check the wrong solution stays") {
    const auto r = second_step(false, true);
    CHECK_FALSE(r.warm_start_replaced);
    CHECK(rotation_error_deg(r.T_next_cur, truth) == Approx(20.0).margin(1e-3));
  }
  SECTION("a right solution stays right") {
    const auto r = second_step(true, false);
    CHECK(r.healthy);
    CHECK(rotation_error_deg(r.T_next_cur, truth) < 0.01);
    CHECK((r.T_next_cur.translation() - truth.translation()).norm() < 1e-3);
  }
}

namespace {

// Ground truth with the consistent-flow shares a model would report: full for the first pair, 2 %
// in the backward direction after it.
class InconsistentAfterFirstPair : public CorrespondenceSource {
 public:
  std::string name() const override { return "inconsistent"; }
  FramePair pair(const dataset::StereoSequence& sequence, size_t i, StageTimings& timings) override {
    FramePair p = gt_.pair(sequence, i, timings);
    p.flow_consistent_forward = 1.0;
    p.flow_consistent_backward = i == 0 ? 1.0 : 0.02;
    return p;
  }

 private:
  GroundTruthCorrespondences gt_;
};

}  // namespace

TEST_CASE("a frame pair with little consistent flow keeps the previous motion when the odometry asks for more", "[pipeline][odometry]") {
  const auto& data = test::synthetic_kitti(6, 160, 96, 7);
  const auto sequence = dataset::open_sequence("kitti", data.root, "00");
  OdometryOptions gated;
  gated.min_flow_consistency = 0.1;
  Odometry odometry(gated, std::make_unique<InconsistentAfterFirstPair>());
  odometry.reset(0, sequence->T_w_c(0));
  const auto first = odometry.step(*sequence);
  REQUIRE(first.healthy);
  const auto second = odometry.step(*sequence);
  CHECK(second.solver_valid);  // the solve itself succeeded; the flow check overrules it
  CHECK_FALSE(second.healthy);
  CHECK(second.flow_consistent_backward == 0.02);
  CHECK(second.T_next_cur.isApprox(first.T_next_cur, 1e-12));
  // The true second motion differs from the first: keeping the first is a visible choice.
  const Eigen::Isometry3d true_second = sequence->T_w_c(2).inverse() * sequence->T_w_c(1);
  CHECK_FALSE(second.T_next_cur.isApprox(true_second, 1e-6));

  // Off (the default), the same pair is solved; and the gt source's NaN shares are never gated.
  Odometry ungated(OdometryOptions{}, std::make_unique<InconsistentAfterFirstPair>());
  ungated.reset(0, sequence->T_w_c(0));
  ungated.step(*sequence);
  const auto solved = ungated.step(*sequence);
  CHECK(solved.healthy);
  CHECK(solved.T_next_cur.isApprox(true_second, 1e-4));
  Odometry plain_gt(gated, std::make_unique<GroundTruthCorrespondences>());
  plain_gt.reset(0, sequence->T_w_c(0));
  plain_gt.step(*sequence);
  CHECK(plain_gt.step(*sequence).healthy);

  OdometryOptions bad;
  bad.min_flow_consistency = 1.5;
  CHECK_THROWS_WITH(bad.validate(), Catch::Matchers::Contains("min_flow_consistency = 1.5 violates 0 <= x <= 1"));
}
