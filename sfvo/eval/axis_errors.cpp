#include "sfvo/eval/axis_errors.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace sfvo::eval {
namespace {

// Below this share of its kind's squared size, an error's spread counts as rounding noise.
constexpr double kConstantSpread = 1e-12;

Eigen::Vector3d mean_of(const std::vector<Eigen::Vector3d>& values) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& v : values) sum += v;
  return sum / static_cast<double>(values.size());
}

Eigen::Vector3d rmse_of(const std::vector<Eigen::Vector3d>& values) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& v : values) sum += v.cwiseAbs2();
  return (sum / static_cast<double>(values.size())).cwiseSqrt();
}

}  // namespace

AxisErrors axis_errors(const RelativePoseErrors& errors) {
  AxisErrors out;
  const auto& r = errors.rotation_xyz_deg;
  const auto& t = errors.translation_xyz_m;
  if (r.size() != t.size()) {
    throw std::invalid_argument("axis_errors: expected as many rotation as translation errors, got " +
                                std::to_string(r.size()) + " and " + std::to_string(t.size()));
  }
  out.count = r.size();
  if (r.empty()) return out;
  out.rotation_mean_deg = mean_of(r);
  out.rotation_rmse_deg = rmse_of(r);
  out.translation_mean_m = mean_of(t);
  out.translation_rmse_m = rmse_of(t);
  // Centred sums in a second pass, as compute_statistics does: small spreads cancel otherwise.
  Eigen::Matrix3d cross = Eigen::Matrix3d::Zero();
  Eigen::Vector3d r_squares = Eigen::Vector3d::Zero(), t_squares = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < r.size(); ++k) {
    const Eigen::Vector3d dr = r[k] - out.rotation_mean_deg, dt = t[k] - out.translation_mean_m;
    cross += dr * dt.transpose();
    r_squares += dr.cwiseAbs2();
    t_squares += dt.cwiseAbs2();
  }
  const double n = static_cast<double>(r.size());
  // An error varies when its spread is more than rounding noise on the size of all three errors of
  // its kind: a component that is 0 up to rounding has no correlation to speak of.
  const double r_scale = out.rotation_rmse_deg.squaredNorm() * n, t_scale = out.translation_rmse_m.squaredNorm() * n;
  const auto varies = [](double centred_squares, double scale) { return centred_squares > kConstantSpread * scale; };
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      out.rotation_translation_correlation(i, j) =
          varies(r_squares(i), r_scale) && varies(t_squares(j), t_scale)
              ? cross(i, j) / (std::sqrt(r_squares(i)) * std::sqrt(t_squares(j)))
              : std::numeric_limits<double>::quiet_NaN();
    }
  }
  return out;
}

}  // namespace sfvo::eval
