#include "sfvo/eval/axis_errors.h"

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "sfvo/eval/statistics.h"

namespace sfvo::eval {
namespace {

// Below this share of its kind's squared size, an error's spread counts as rounding noise.
constexpr double kConstantSpread = 1e-12;

// Mean, rmse and spread of each component, from compute_statistics (which takes the spread in
// two passes, so that small spreads do not cancel).
struct ComponentStatistics {
  Eigen::Vector3d mean, rmse, std;
};

ComponentStatistics component_statistics(const std::vector<Eigen::Vector3d>& values) {
  ComponentStatistics out;
  std::vector<double> component(values.size());
  for (int axis = 0; axis < 3; ++axis) {
    for (std::size_t k = 0; k < values.size(); ++k) component[k] = values[k](axis);
    const ErrorStatistics stats = compute_statistics(component);
    out.mean(axis) = stats.mean;
    out.rmse(axis) = stats.rmse;
    out.std(axis) = stats.std;
  }
  return out;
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
  const ComponentStatistics rs = component_statistics(r), ts = component_statistics(t);
  out.rotation_mean_deg = rs.mean;
  out.rotation_rmse_deg = rs.rmse;
  out.translation_mean_m = ts.mean;
  out.translation_rmse_m = ts.rmse;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < r.size(); ++k) covariance += (r[k] - rs.mean) * (t[k] - ts.mean).transpose();
  covariance /= static_cast<double>(r.size());
  // An error varies when its spread is more than rounding noise on the size of all three errors of
  // its kind: a component that is 0 up to rounding has no correlation to speak of.
  const auto varies = [](double std, const Eigen::Vector3d& rmse) {
    return std * std > kConstantSpread * rmse.squaredNorm();
  };
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      out.rotation_translation_correlation(i, j) =
          varies(rs.std(i), rs.rmse) && varies(ts.std(j), ts.rmse) ? covariance(i, j) / (rs.std(i) * ts.std(j))
                                                                   : std::numeric_limits<double>::quiet_NaN();
    }
  }
  return out;
}

}  // namespace sfvo::eval
