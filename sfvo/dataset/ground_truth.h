#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace sfvo::dataset {

/// A pose with its timestamp. Frames: T_w_x maps points of the tracked frame x into the world.
struct TimedPose {
  int64_t timestamp_ns = 0;
  Eigen::Isometry3d T_w_x = Eigen::Isometry3d::Identity();
};

/// The pose at `timestamp_ns` from a trajectory sorted by time: linear in position and slerp in
/// rotation between the two samples around it; nullopt outside the trajectory or where those two
/// samples are more than `max_gap_ns` apart (a tracking dropout).
std::optional<Eigen::Isometry3d> interpolate_pose(const std::vector<TimedPose>& trajectory, int64_t timestamp_ns,
                                                  int64_t max_gap_ns);

/// Reads EuRoC's state_groundtruth_estimate0/data.csv (or a leica/vicon data.csv): timestamp [ns],
/// p_RS_R xyz, q_RS wxyz, then any further columns. Throws InputError naming file and line for a
/// short line, a non-number, a quaternion far from unit norm, or timestamps that do not increase.
std::vector<TimedPose> read_euroc_ground_truth(const std::string& path);

/// Reads a TUM trajectory: "timestamp[s] tx ty tz qx qy qz qw" per line, '#' comments. Throws
/// InputError naming file and line as above.
std::vector<TimedPose> read_tum_trajectory(const std::string& path);

/// A rotation from a quaternion given as (w, x, y, z); throws InputError naming path and line when
/// its norm is not within 1e-2 of 1 (it is normalized otherwise).
Eigen::Matrix3d rotation_from_quaternion(double w, double x, double y, double z, const std::string& path, long line);

}  // namespace sfvo::dataset
