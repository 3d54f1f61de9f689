#include "sfvo/eval/trajectory_io.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "sfvo/core/atomic_file.h"
#include "sfvo/core/error.h"

namespace sfvo::eval {
namespace {

// A KITTI rotation block may deviate from orthonormality by float rounding (~1e-7); anything far
// beyond that is not a pose but a wrong file (e.g. a camera matrix or a transposed layout).
constexpr double kRotationTolerance = 1e-3;
constexpr double kMinQuaternionNorm = 1e-6;

std::string quoted(const std::string& text) {
  constexpr std::size_t kMaxShown = 40;
  if (text.size() <= kMaxShown) return "'" + text + "'";
  return "'" + text.substr(0, kMaxShown) + "...'";
}

std::string trim(const std::string& text) {
  const auto begin = text.find_first_not_of(" \t\r\n");
  if (begin == std::string::npos) return "";
  const auto end = text.find_last_not_of(" \t\r\n");
  return text.substr(begin, end - begin + 1);
}

std::vector<std::string> split_fields(const std::string& line, TrajectoryFormat format) {
  std::vector<std::string> fields;
  if (format == TrajectoryFormat::kEuroc) {
    std::stringstream stream(line);
    std::string field;
    while (std::getline(stream, field, ',')) fields.push_back(trim(field));
    // "a,b," has an empty last field that getline drops; keep it so the count is reported honestly.
    if (!line.empty() && line.back() == ',') fields.emplace_back();
  } else {
    std::istringstream stream(line);
    std::string field;
    while (stream >> field) fields.push_back(field);
  }
  return fields;
}

double parse_number(const std::string& field, const std::string& path, long line) {
  if (field.empty()) throw_input_error(path, line, "a number", "an empty field");
  char* end = nullptr;
  const double value = std::strtod(field.c_str(), &end);
  if (end != field.c_str() + field.size()) throw_input_error(path, line, "a number", quoted(field));
  // strtod accepts "nan" and "inf" and turns overflow into inf: none of them is a pose.
  if (!std::isfinite(value)) {
    throw_input_error(path, line, "a finite number", quoted(field));
  }
  return value;
}

Eigen::Quaterniond normalized_quaternion(double w, double x, double y, double z, const std::string& path,
                                         long line) {
  Eigen::Quaterniond q(w, x, y, z);
  const double norm = q.norm();
  if (!(norm > kMinQuaternionNorm)) {
    std::ostringstream got;
    got << "a quaternion of norm " << norm;
    throw_input_error(path, line, "a quaternion that can be normalised", got.str());
  }
  q.coeffs() /= norm;
  return q;
}

Eigen::Isometry3d kitti_pose(const std::vector<double>& v, const std::string& path, long line) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = v[static_cast<std::size_t>(4 * r + c)];
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  const double orthonormality_error = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double det = R.determinant();
  if (!(orthonormality_error < kRotationTolerance) || !(det > 0.0)) {
    std::ostringstream got;
    got << "|R^T R - I|max = " << orthonormality_error << ", det(R) = " << det;
    throw_input_error(path, line, "a rotation matrix in the first 3 columns", got.str());
  }
  Eigen::Isometry3d T;
  T.matrix() = m;
  return T;
}

}  // namespace

Trajectory read_trajectory(const std::string& path, TrajectoryFormat format) {
  std::ifstream in(path);
  if (!in) throw_input_error(path, "cannot open for reading");
  const std::size_t expected_fields = format == TrajectoryFormat::kKitti ? 12 : 8;
  const std::string unit = format == TrajectoryFormat::kEuroc ? "comma separated numbers" : "numbers";

  Trajectory trajectory;
  std::string text;
  long line = 0;
  std::vector<double> values;
  while (std::getline(in, text)) {
    ++line;
    const std::string content = trim(text);
    if (content.empty() || content[0] == '#') continue;
    const std::vector<std::string> fields = split_fields(content, format);
    const bool count_ok = format == TrajectoryFormat::kEuroc ? fields.size() >= expected_fields
                                                             : fields.size() == expected_fields;
    if (!count_ok) {
      const std::string expected =
          (format == TrajectoryFormat::kEuroc ? "at least " : "") + std::to_string(expected_fields) + " " + unit;
      throw_input_error(path, line, expected, std::to_string(fields.size()));
    }
    values.assign(expected_fields, 0.0);
    for (std::size_t i = 0; i < expected_fields; ++i) values[i] = parse_number(fields[i], path, line);
    // The remaining EuRoC columns (velocity, biases) are not part of the pose, but they must still be
    // numbers: a malformed line is a broken file whichever column it is in.
    for (std::size_t i = expected_fields; i < fields.size(); ++i) parse_number(fields[i], path, line);

    if (format == TrajectoryFormat::kKitti) {
      trajectory.T_w_c.push_back(kitti_pose(values, path, line));
      continue;
    }
    const double timestamp_s = format == TrajectoryFormat::kEuroc ? values[0] / 1e9 : values[0];
    if (!trajectory.timestamps_s.empty() && !(timestamp_s > trajectory.timestamps_s.back())) {
      std::ostringstream expected, got;
      expected << std::setprecision(15) << "a timestamp after " << trajectory.timestamps_s.back() << " s";
      got << std::setprecision(15) << timestamp_s << " s";
      throw_input_error(path, line, expected.str(), got.str());
    }
    const Eigen::Quaterniond q = format == TrajectoryFormat::kEuroc
                                     ? normalized_quaternion(values[4], values[5], values[6], values[7], path, line)
                                     : normalized_quaternion(values[7], values[4], values[5], values[6], path, line);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q.toRotationMatrix();
    T.translation() = Eigen::Vector3d(values[1], values[2], values[3]);
    trajectory.timestamps_s.push_back(timestamp_s);
    trajectory.T_w_c.push_back(T);
  }
  if (in.bad()) throw_input_error(path, line, "a readable file", "a read error");
  if (trajectory.T_w_c.empty()) {
    throw_input_error(path, 0, "at least one pose in " + to_string(format) + " format", "none");
  }
  return trajectory;
}

void write_kitti_trajectory(const std::string& path, const Trajectory& trajectory) {
  write_file_atomically(path, [&](std::ostream& out) {
    out << std::scientific << std::setprecision(9);
    for (const Eigen::Isometry3d& T : trajectory.T_w_c) {
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) out << T.matrix()(r, c) << (r == 2 && c == 3 ? '\n' : ' ');
    }
  });
}

void write_tum_trajectory(const std::string& path, const Trajectory& trajectory) {
  if (!trajectory.has_timestamps()) {
    throw_input_error(path, 0, "a trajectory with one timestamp per pose for the TUM format",
                      std::to_string(trajectory.timestamps_s.size()) + " timestamps for " +
                          std::to_string(trajectory.size()) + " poses");
  }
  write_file_atomically(path, [&](std::ostream& out) {
    out << "# timestamp tx ty tz qx qy qz qw\n";
    for (std::size_t i = 0; i < trajectory.size(); ++i) {
      const Eigen::Isometry3d& T = trajectory.T_w_c[i];
      const Eigen::Quaterniond q(T.rotation());
      const Eigen::Vector3d t = T.translation();
      out << std::fixed << std::setprecision(9) << trajectory.timestamps_s[i] << std::scientific
          << std::setprecision(9) << ' ' << t.x() << ' ' << t.y() << ' ' << t.z() << ' ' << q.x() << ' ' << q.y()
          << ' ' << q.z() << ' ' << q.w() << '\n';
    }
  });
}

}  // namespace sfvo::eval
