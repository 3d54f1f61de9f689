#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "sfvo/eval/evaluation.h"
#include "tests/support.h"

using sfvo::eval::TrajectoryFormat;

namespace {

// A helix sampled at 200 Hz, the EuRoC ground truth's rate (t in seconds).
Eigen::Isometry3d helix(double t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.5 * t, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(3.0 * std::cos(0.5 * t), 3.0 * std::sin(0.5 * t), 0.2 * t);
  return T;
}

}  // namespace

TEST_CASE("a TUM estimate in its own world frame evaluates against EuRoC ground truth", "[eval][mixed]") {
  const std::string dir = sfvo::test::make_temp_dir("mixed");
  const long long start_ns = 1403636579763555584LL;
  {
    std::ofstream gt(dir + "/data.csv");
    gt << "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []\n";
    char line[256];
    for (int i = 0; i <= 2000; ++i) {  // 10 s at 5 ms
      const double t = 0.005 * i;
      const Eigen::Isometry3d T = helix(t);
      const Eigen::Quaterniond q(T.linear());
      const Eigen::Vector3d p = T.translation();
      std::snprintf(line, sizeof(line), "%lld,%.9f,%.9f,%.9f,%.12f,%.12f,%.12f,%.12f\n", start_ns + 5000000LL * i,
                    p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z());
      gt << line;
    }
  }
  // The estimate: 20 Hz camera stamps 2 ms after the ground-truth samples, in a world frame that is
  // rotated and shifted against the ground truth's, as an odometry's first-camera frame is.
  Eigen::Isometry3d T_est_gt = Eigen::Isometry3d::Identity();
  T_est_gt.linear() = Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, -0.2, 1.0).normalized()).toRotationMatrix();
  T_est_gt.translation() = Eigen::Vector3d(-4.0, 2.0, 0.5);
  {
    std::ofstream est(dir + "/est.tum");
    est << "# timestamp tx ty tz qx qy qz qw\n";
    char line[256];
    for (int k = 0; k < 200; ++k) {  // every 10th ground-truth sample, stamped +2 ms
      const double t = 0.05 * k + 0.002;
      const Eigen::Isometry3d T = T_est_gt * helix(0.05 * k);
      const Eigen::Quaterniond q(T.linear());
      const Eigen::Vector3d p = T.translation();
      std::snprintf(line, sizeof(line), "%.9f %.9f %.9f %.9f %.12f %.12f %.12f %.12f\n", start_ns * 1e-9 + t, p.x(),
                    p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
      est << line;
    }
  }
  const auto result = sfvo::eval::evaluate_files(dir + "/data.csv", TrajectoryFormat::kEuroc, dir + "/est.tum",
                                                 TrajectoryFormat::kTum);
  CHECK(result.associated_by_timestamp);
  CHECK(result.matched_poses == 200);
  CHECK(result.ate_m.rmse < 1e-6);
  CHECK(result.rpe_rotation_deg.max < 1e-5);
  CHECK((result.alignment_transform.R - T_est_gt.linear().transpose()).norm() < 1e-6);
  // Without alignment the frames differ by metres; with a tight max_diff nothing associates.
  sfvo::eval::EvaluationOptions raw;
  raw.alignment = sfvo::eval::Alignment::kNone;
  CHECK(sfvo::eval::evaluate_files(dir + "/data.csv", TrajectoryFormat::kEuroc, dir + "/est.tum",
                                   TrajectoryFormat::kTum, raw).ate_m.rmse > 1.0);
  sfvo::eval::EvaluationOptions tight;
  tight.association.max_time_diff_s = 0.001;
  CHECK_THROWS_WITH(sfvo::eval::evaluate_files(dir + "/data.csv", TrajectoryFormat::kEuroc, dir + "/est.tum",
                                               TrajectoryFormat::kTum, tight),
                    Catch::StartsWith(dir + "/est.tum: expected timestamps within 0.001 s of " + dir + "/data.csv"));
}
