#include "sfvo/eval/association.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "sfvo/core/error.h"

namespace sfvo::eval {
namespace {

// Index of the stamp in the increasing `stamps` nearest to `query` (the first of two equally near,
// as numpy's argmin picks), found by bisection rather than evo's full scan.
std::size_t nearest_index(const std::vector<double>& stamps, double offset, double query) {
  const auto it = std::lower_bound(stamps.begin(), stamps.end(), query,
                                   [offset](double stamp, double q) { return stamp + offset < q; });
  const std::size_t upper = static_cast<std::size_t>(it - stamps.begin());
  if (upper == 0) return 0;
  if (upper == stamps.size()) return stamps.size() - 1;
  const double below = std::abs(stamps[upper - 1] + offset - query);
  const double above = std::abs(stamps[upper] + offset - query);
  return above < below ? upper : upper - 1;
}

}  // namespace

Association associate(const Trajectory& gt, const std::string& gt_path, const Trajectory& est,
                      const std::string& est_path, const AssociationOptions& options) {
  Association association;
  if (!gt.has_timestamps() || !est.has_timestamps()) {
    if (gt.size() != est.size()) {
      throw_input_error(est_path, 0,
                        std::to_string(gt.size()) + " poses, as many as " + gt_path +
                            " (without timestamps poses pair by index)",
                        std::to_string(est.size()));
    }
    for (std::size_t i = 0; i < gt.size(); ++i) {
      association.gt_index.push_back(i);
      association.est_index.push_back(i);
    }
    return association;
  }

  association.by_timestamp = true;
  // evo walks the shorter trajectory and looks each stamp up in the longer one; the estimate counts
  // as the shorter one on a tie. The offset always shifts the estimate's stamps.
  const bool est_longer = est.size() > gt.size();
  const std::vector<double>& short_stamps = est_longer ? gt.timestamps_s : est.timestamps_s;
  const std::vector<double>& long_stamps = est_longer ? est.timestamps_s : gt.timestamps_s;
  const double short_offset = est_longer ? 0.0 : options.time_offset_s;
  const double long_offset = est_longer ? options.time_offset_s : 0.0;
  for (std::size_t i = 0; i < short_stamps.size(); ++i) {
    const double query = short_stamps[i] + short_offset;
    const std::size_t j = nearest_index(long_stamps, long_offset, query);
    if (std::abs(long_stamps[j] + long_offset - query) <= options.max_time_diff_s) {
      association.gt_index.push_back(est_longer ? i : j);
      association.est_index.push_back(est_longer ? j : i);
    }
  }
  if (association.size() == 0) {
    std::ostringstream expected, got;
    expected << std::setprecision(15) << "timestamps within " << options.max_time_diff_s << " s of " << gt_path
             << " (time offset " << options.time_offset_s << " s)";
    got << std::setprecision(15) << "none: estimate spans [" << est.timestamps_s.front() << ", "
        << est.timestamps_s.back() << "] s, ground truth [" << gt.timestamps_s.front() << ", "
        << gt.timestamps_s.back() << "] s";
    throw_input_error(est_path, 0, expected.str(), got.str());
  }
  return association;
}

Trajectory select_poses(const Trajectory& trajectory, const std::vector<std::size_t>& indices) {
  Trajectory selected;
  const bool timed = trajectory.has_timestamps();
  selected.T_w_c.reserve(indices.size());
  for (std::size_t index : indices) {
    selected.T_w_c.push_back(trajectory.T_w_c.at(index));
    if (timed) selected.timestamps_s.push_back(trajectory.timestamps_s.at(index));
  }
  return selected;
}

}  // namespace sfvo::eval
