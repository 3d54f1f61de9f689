#include "sfvo/dataset/ground_truth.h"

#include "sfvo/core/error.h"
#include "sfvo/dataset/text_parsing.h"

#include <algorithm>
#include <cmath>

namespace sfvo::dataset {
namespace {

void check_increasing(const std::vector<TimedPose>& poses, const std::string& path, long line) {
  if (poses.size() >= 2 && poses.back().timestamp_ns <= poses[poses.size() - 2].timestamp_ns) {
    throw_input_error(path, line, "timestamps increasing after " + std::to_string(poses[poses.size() - 2].timestamp_ns),
                      std::to_string(poses.back().timestamp_ns));
  }
}

}  // namespace

Eigen::Matrix3d rotation_from_quaternion(double w, double x, double y, double z, const std::string& path, long line) {
  Eigen::Quaterniond q(w, x, y, z);
  const double norm = q.norm();
  if (!(std::abs(norm - 1.0) <= 1e-2)) throw_input_error(path, line, "a unit quaternion", "norm " + std::to_string(norm));
  return q.normalized().toRotationMatrix();
}

std::optional<Eigen::Isometry3d> interpolate_pose(const std::vector<TimedPose>& trajectory, int64_t t, int64_t max_gap_ns) {
  if (trajectory.empty() || t < trajectory.front().timestamp_ns || t > trajectory.back().timestamp_ns) return std::nullopt;
  auto it = std::lower_bound(trajectory.begin(), trajectory.end(), t,
                             [](const TimedPose& p, int64_t value) { return p.timestamp_ns < value; });
  if (it->timestamp_ns == t) return it->T_w_x;
  const TimedPose& b = *it;
  const TimedPose& a = *(it - 1);
  if (b.timestamp_ns - a.timestamp_ns > max_gap_ns) return std::nullopt;
  const double s = static_cast<double>(t - a.timestamp_ns) / static_cast<double>(b.timestamp_ns - a.timestamp_ns);
  const Eigen::Quaterniond qa(a.T_w_x.linear()), qb(b.T_w_x.linear());
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = qa.slerp(s, qb).toRotationMatrix();
  out.translation() = (1.0 - s) * a.T_w_x.translation() + s * b.T_w_x.translation();
  return out;
}

std::vector<TimedPose> read_euroc_ground_truth(const std::string& path) {
  std::vector<TimedPose> poses;
  for (const auto& line : read_lines(path)) {
    if (trim(line.text)[0] == '#') continue;
    const auto fields = split(line.text, ",");
    if (fields.size() < 8) {
      throw_input_error(path, line.number, "at least 8 comma-separated columns (timestamp, p xyz, q wxyz)",
                        std::to_string(fields.size()));
    }
    TimedPose p;
    p.timestamp_ns = parse_int64(fields[0], path, line.number, "a timestamp in nanoseconds");
    double v[7];
    for (int k = 0; k < 7; ++k) v[k] = parse_double(fields[static_cast<size_t>(k) + 1], path, line.number, "a number");
    p.T_w_x.linear() = rotation_from_quaternion(v[3], v[4], v[5], v[6], path, line.number);
    p.T_w_x.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    poses.push_back(p);
    check_increasing(poses, path, line.number);
  }
  if (poses.empty()) throw_input_error(path, 0, "at least one ground-truth pose", "none");
  return poses;
}

std::vector<TimedPose> read_tum_trajectory(const std::string& path) {
  std::vector<TimedPose> poses;
  for (const auto& line : read_lines(path)) {
    if (trim(line.text)[0] == '#') continue;
    const auto fields = split(line.text, " \t,");
    if (fields.size() != 8) {
      throw_input_error(path, line.number, "8 numbers 'timestamp tx ty tz qx qy qz qw'", std::to_string(fields.size()));
    }
    double v[8];
    for (int k = 0; k < 8; ++k) v[k] = parse_double(fields[static_cast<size_t>(k)], path, line.number, "a number");
    TimedPose p;
    p.timestamp_ns = std::llround(v[0] * 1e9);
    p.T_w_x.linear() = rotation_from_quaternion(v[7], v[4], v[5], v[6], path, line.number);
    p.T_w_x.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    poses.push_back(p);
    check_increasing(poses, path, line.number);
  }
  if (poses.empty()) throw_input_error(path, 0, "at least one pose", "none");
  return poses;
}

}  // namespace sfvo::dataset
