#include "sfvo/eval/umeyama.h"

#include <Eigen/SVD>

#include <limits>
#include <sstream>

#include "sfvo/core/error.h"

namespace sfvo::eval {

Alignment parse_alignment(const std::string& name, const std::string& what) {
  if (name == "none") return Alignment::kNone;
  if (name == "se3") return Alignment::kSe3;
  if (name == "sim3") return Alignment::kSim3;
  throw InputError(what + ": expected one of se3, sim3, none, got '" + name + "'");
}

std::string to_string(Alignment alignment) {
  switch (alignment) {
    case Alignment::kNone: return "none";
    case Alignment::kSe3: return "se3";
    case Alignment::kSim3: return "sim3";
  }
  return "unknown";
}

Similarity3 umeyama_alignment(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, bool with_scale) {
  if (source.cols() != target.cols()) {
    throw InputError("umeyama alignment: expected as many target as source points, got " +
                     std::to_string(target.cols()) + " and " + std::to_string(source.cols()));
  }
  const Eigen::Index n = source.cols();
  if (n < 3) {
    throw InputError("alignment: expected at least 3 matched poses, got " + std::to_string(n));
  }
  const Eigen::Vector3d mean_source = source.rowwise().mean();
  const Eigen::Vector3d mean_target = target.rowwise().mean();
  const Eigen::Matrix3Xd centered_source = source.colwise() - mean_source;
  const Eigen::Matrix3Xd centered_target = target.colwise() - mean_target;
  const double variance_source = centered_source.squaredNorm() / static_cast<double>(n);
  const Eigen::Matrix3d covariance = centered_target * centered_source.transpose() / static_cast<double>(n);

  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d d = svd.singularValues();
  const int rank = (d.array() > std::numeric_limits<double>::epsilon()).count();
  if (rank < 2) {
    std::ostringstream got;
    got << "singular values " << d.transpose() << " (the positions lie on a line or a point)";
    throw InputError("alignment: expected matched positions that span a plane, got " + got.str());
  }
  // The sign flip keeps a proper rotation when the best orthogonal fit would be a reflection.
  Eigen::Vector3d s = Eigen::Vector3d::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) s(2) = -1.0;

  Similarity3 result;
  result.R = svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
  result.scale = with_scale ? d.dot(s) / variance_source : 1.0;
  result.t = mean_target - result.scale * result.R * mean_source;
  return result;
}

Similarity3 align_positions(const Trajectory& gt, const Trajectory& est, Alignment alignment) {
  if (alignment == Alignment::kNone) return Similarity3{};
  Eigen::Matrix3Xd source(3, static_cast<Eigen::Index>(est.size()));
  Eigen::Matrix3Xd target(3, static_cast<Eigen::Index>(gt.size()));
  for (std::size_t k = 0; k < est.size(); ++k) source.col(static_cast<Eigen::Index>(k)) = est.position(k);
  for (std::size_t k = 0; k < gt.size(); ++k) target.col(static_cast<Eigen::Index>(k)) = gt.position(k);
  return umeyama_alignment(source, target, alignment == Alignment::kSim3);
}

Trajectory transformed(const Trajectory& trajectory, const Similarity3& similarity) {
  Trajectory result;
  result.timestamps_s = trajectory.timestamps_s;
  result.T_w_c.reserve(trajectory.size());
  for (const Eigen::Isometry3d& T : trajectory.T_w_c) {
    Eigen::Isometry3d moved;
    moved.matrix() = Eigen::Matrix4d::Identity();
    moved.linear() = similarity.R * T.linear();
    moved.translation() = similarity.scale * (similarity.R * T.translation()) + similarity.t;
    result.T_w_c.push_back(moved);
  }
  return result;
}

}  // namespace sfvo::eval
