#include "sfvo/eval/translation_scale.h"

#include <stdexcept>
#include <string>
#include <vector>

namespace sfvo::eval {

TranslationScale translation_scale(const Trajectory& gt, const Trajectory& est, std::size_t delta_frames,
                                   double min_motion_m) {
  if (gt.size() != est.size() || delta_frames == 0) {
    throw std::invalid_argument("translation_scale: expected equally long trajectories and delta >= 1, got " +
                                std::to_string(gt.size()) + ", " + std::to_string(est.size()) + " poses, delta " +
                                std::to_string(delta_frames));
  }
  TranslationScale scale;
  std::vector<double> shares;
  for (std::size_t k = 0; k + delta_frames < gt.size(); k += delta_frames) {
    const Eigen::Vector3d t_gt = (gt.T_w_c[k].inverse() * gt.T_w_c[k + delta_frames]).translation();
    const Eigen::Vector3d t_est = (est.T_w_c[k].inverse() * est.T_w_c[k + delta_frames]).translation();
    const double length_sq = t_gt.squaredNorm();
    if (!(length_sq >= min_motion_m * min_motion_m)) {
      ++scale.still_pairs;
      continue;
    }
    shares.push_back(t_est.dot(t_gt) / length_sq);
  }
  scale.share = compute_statistics(shares);
  return scale;
}

}  // namespace sfvo::eval
