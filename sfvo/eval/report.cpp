#include "sfvo/eval/report.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "sfvo/core/atomic_file.h"
#include "sfvo/core/fixed_format.h"

namespace sfvo::eval {
namespace {

nlohmann::json value_or_null(bool defined, double value) { return defined ? nlohmann::json(value) : nlohmann::json(); }

nlohmann::json xyz(const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

nlohmann::json axis_json(const AxisErrors& axes) {
  if (axes.count == 0) return nlohmann::json();
  nlohmann::json correlation = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int j = 0; j < 3; ++j) {
      const double c = axes.rotation_translation_correlation(i, j);
      row.push_back(value_or_null(std::isfinite(c), c));
    }
    correlation.push_back(row);
  }
  nlohmann::json json;
  json["rotation_deg_mean"] = xyz(axes.rotation_mean_deg);
  json["rotation_deg_rmse"] = xyz(axes.rotation_rmse_deg);
  json["translation_m_mean"] = xyz(axes.translation_mean_m);
  json["translation_m_rmse"] = xyz(axes.translation_rmse_m);
  json["correlation_rotation_translation"] = correlation;
  return json;
}

std::string xyz_text(const Eigen::Vector3d& v, int decimals) {
  return fixed(v.x(), decimals) + " " + fixed(v.y(), decimals) + " " + fixed(v.z(), decimals);
}

std::string alignment_description(const EvaluationResult& result) {
  switch (result.alignment) {
    case Alignment::kNone: return "none (estimate compared as given)";
    case Alignment::kSe3: return "SE(3) Umeyama (rotation + translation, no scale)";
    case Alignment::kSim3: return "Sim(3) Umeyama (rotation + translation + scale " +
                                  fixed(result.alignment_transform.scale, 6) + ")";
  }
  return "unknown";
}

}  // namespace

nlohmann::json to_json(const EvaluationResult& result) {
  const bool ate = result.ate_m.count > 0;
  const bool rpe = result.rpe_translation_m.count > 0;
  const bool kitti = result.kitti.has_value();
  nlohmann::json json;
  json["ate_rmse"] = value_or_null(ate, result.ate_m.rmse);
  json["ate_mean"] = value_or_null(ate, result.ate_m.mean);
  json["ate_median"] = value_or_null(ate, result.ate_m.median);
  json["ate_std"] = value_or_null(ate, result.ate_m.std);
  json["ate_min"] = value_or_null(ate, result.ate_m.min);
  json["ate_max"] = value_or_null(ate, result.ate_m.max);
  json["rpe_trans_rmse"] = value_or_null(rpe, result.rpe_translation_m.rmse);
  json["rpe_trans_mean"] = value_or_null(rpe, result.rpe_translation_m.mean);
  // The median and max say whether an rmse comes from one bad frame or from all of them.
  json["rpe_trans_median"] = value_or_null(rpe, result.rpe_translation_m.median);
  json["rpe_trans_max"] = value_or_null(rpe, result.rpe_translation_m.max);
  json["rpe_rot_deg_rmse"] = value_or_null(rpe, result.rpe_rotation_deg.rmse);
  json["rpe_rot_deg_mean"] = value_or_null(rpe, result.rpe_rotation_deg.mean);
  json["rpe_rot_deg_median"] = value_or_null(rpe, result.rpe_rotation_deg.median);
  json["rpe_rot_deg_max"] = value_or_null(rpe, result.rpe_rotation_deg.max);
  // By axis of the camera frame: biases (the means) and errors that trade against each other.
  json["rpe_axes"] = axis_json(result.rpe_axes);
  // Steps too short (under 1) or too long, apart from their direction: null when nothing moves.
  const ErrorStatistics& share = result.rpe_translation_scale.share;
  json["rpe_trans_scale_median"] = value_or_null(share.count > 0, share.median);
  json["rpe_trans_scale_mean"] = value_or_null(share.count > 0, share.mean);
  json["rpe_trans_scale_pairs"] = share.count;
  json["kitti_t_err_percent"] = value_or_null(kitti, kitti ? result.kitti->t_err_percent : 0.0);
  json["kitti_r_err_deg_per_100m"] = value_or_null(kitti, kitti ? result.kitti->r_err_deg_per_100m : 0.0);
  json["matched_poses"] = result.matched_poses;
  json["alignment"] = to_string(result.alignment);
  return json;
}

std::string format_report(const EvaluationResult& result) {
  std::ostringstream out;
  out << "matched poses: " << result.matched_poses
      << (result.associated_by_timestamp ? " (associated by timestamp)" : " (paired by index)") << "\n";
  out << "alignment:     " << alignment_description(result) << "\n";
  const ErrorStatistics& a = result.ate_m;
  out << "ATE translation [m]\n"
      << "  rmse   " << fixed(a.rmse, 6) << "\n  mean   " << fixed(a.mean, 6) << "\n  median " << fixed(a.median, 6)
      << "\n  std    " << fixed(a.std, 6) << "\n  min    " << fixed(a.min, 6) << "\n  max    " << fixed(a.max, 6)
      << "\n";
  if (result.rpe_translation_m.count > 0) {
    out << "RPE (" << result.rpe_translation_m.count << " consecutive pairs)\n"
        << "  translation [m]  rmse " << fixed(result.rpe_translation_m.rmse, 6) << "  mean "
        << fixed(result.rpe_translation_m.mean, 6) << "  median " << fixed(result.rpe_translation_m.median, 6)
        << "  max " << fixed(result.rpe_translation_m.max, 6) << "\n"
        << "  rotation [deg]   rmse " << fixed(result.rpe_rotation_deg.rmse, 6) << "  mean "
        << fixed(result.rpe_rotation_deg.mean, 6) << "  median " << fixed(result.rpe_rotation_deg.median, 6)
        << "  max " << fixed(result.rpe_rotation_deg.max, 6) << "\n";
    const AxisErrors& axes = result.rpe_axes;
    out << "  by camera axis (x y z)\n"
        << "    translation [m]  mean " << xyz_text(axes.translation_mean_m, 4) << "  rmse "
        << xyz_text(axes.translation_rmse_m, 4) << "\n"
        << "    rotation [deg]   mean " << xyz_text(axes.rotation_mean_deg, 4) << "  rmse "
        << xyz_text(axes.rotation_rmse_deg, 4) << "\n";
    const ErrorStatistics& share = result.rpe_translation_scale.share;
    out << "  translation along the true motion, share of its length: ";
    if (share.count > 0) {
      out << "median " << fixed(share.median, 4) << "  mean " << fixed(share.mean, 4) << " (" << share.count
          << " pairs that move)\n";
    } else {
      out << "n/a (no pair moves 1 mm)\n";
    }
  } else {
    out << "RPE: n/a (fewer than two matched poses)\n";
  }
  if (result.kitti) {
    out << "KITTI odometry (" << result.kitti->segments << " segments of 100..800 m)\n"
        << "  translational error " << fixed(result.kitti->t_err_percent, 4) << " %\n"
        << "  rotational error    " << fixed(result.kitti->r_err_deg_per_100m, 4) << " deg/100 m\n";
  } else {
    out << "KITTI odometry: n/a (ground-truth path shorter than the shortest segment)\n";
  }
  return out.str();
}

void write_json_report(const std::string& path, const EvaluationResult& result) {
  const std::string text = to_json(result).dump(2);
  write_file_atomically(path, [&](std::ostream& out) { out << text << "\n"; });
}

}  // namespace sfvo::eval
