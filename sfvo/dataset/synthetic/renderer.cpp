#include "sfvo/dataset/synthetic/renderer.h"

#include <atomic>
#include <cmath>
#include <functional>
#include <thread>

namespace sfvo::dataset::synthetic {
namespace {

void distort(const std::array<double, 4>& k, double x, double y, double* xd, double* yd) {
  const double r2 = x * x + y * y;
  const double radial = 1.0 + k[0] * r2 + k[1] * r2 * r2;
  *xd = x * radial + 2.0 * k[2] * x * y + k[3] * (r2 + 2.0 * x * x);
  *yd = y * radial + k[2] * (r2 + 2.0 * y * y) + 2.0 * k[3] * x * y;
}

// Largest angle between the optical axis and a ray through the image border (sampled along the
// border, which also covers distortion), plus a small margin.
double half_field_of_view(const CameraModel& camera) {
  double widest = 0.0;
  const int steps = 16;
  for (int k = 0; k <= steps; ++k) {
    const double u = -0.5 + (camera.width) * k / static_cast<double>(steps);
    const double v = -0.5 + (camera.height) * k / static_cast<double>(steps);
    for (const auto& [x, y] : {std::pair{u, -0.5}, std::pair{u, camera.height - 0.5}, std::pair{-0.5, v},
                               std::pair{camera.width - 0.5, v}}) {
      const Eigen::Vector3d r = camera.ray(x, y);
      widest = std::max(widest, std::acos(r.z() / r.norm()));
    }
  }
  return widest + 0.02;
}

}  // namespace

void parallel_rows(int rows, int threads, const std::function<void(int)>& body) {
  const int n = std::max(1, std::min(rows, threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency())));
  if (n == 1) {
    for (int y = 0; y < rows; ++y) body(y);
    return;
  }
  std::atomic<int> next{0};
  std::vector<std::thread> pool;
  for (int i = 0; i < n; ++i) {
    pool.emplace_back([&]() {
      for (int y = next++; y < rows; y = next++) body(y);
    });
  }
  for (auto& t : pool) t.join();
}

Eigen::Vector3d CameraModel::ray(double u, double v) const {
  const double xd = (u - cx) / fx;
  const double yd = (v - cy) / fy;
  if (!distorted()) return Eigen::Vector3d(xd, yd, 1.0);
  // Newton on distort(x, y) = (xd, yd) with the analytic Jacobian.
  const auto& k = distortion;
  double x = xd, y = yd;
  for (int it = 0; it < 30; ++it) {
    double fx_, fy_;
    distort(k, x, y, &fx_, &fy_);
    const double ex = fx_ - xd, ey = fy_ - yd;
    if (std::abs(ex) + std::abs(ey) < 1e-14) break;
    const double r2 = x * x + y * y;
    const double radial = 1.0 + k[0] * r2 + k[1] * r2 * r2;
    const double dradial = 2.0 * k[0] + 4.0 * k[1] * r2;  // d radial / d (r2) times 2
    const double j00 = radial + x * dradial * x + 2.0 * k[2] * y + 6.0 * k[3] * x;
    const double j01 = x * dradial * y + 2.0 * k[2] * x + 2.0 * k[3] * y;
    const double j10 = y * dradial * x + 2.0 * k[2] * x + 2.0 * k[3] * y;
    const double j11 = radial + y * dradial * y + 6.0 * k[2] * y + 2.0 * k[3] * x;
    const double det = j00 * j11 - j01 * j10;
    if (std::abs(det) < 1e-12) break;
    x -= (j11 * ex - j01 * ey) / det;
    y -= (-j10 * ex + j00 * ey) / det;
  }
  return Eigen::Vector3d(x, y, 1.0);
}

bool CameraModel::project(const Eigen::Vector3d& X_c, double* u, double* v) const {
  if (X_c.z() <= 1e-9) return false;
  double x = X_c.x() / X_c.z(), y = X_c.y() / X_c.z();
  if (distorted()) distort(distortion, x, y, &x, &y);
  *u = fx * x + cx;
  *v = fy * y + cy;
  return true;
}

RenderedView render_view(const Scene& scene, const CameraModel& camera, const Eigen::Isometry3d& T_w_c,
                         double time_s, const RenderOptions& options) {
  const int W = camera.width, H = camera.height;
  RenderedView view;
  view.image = cv::Mat(H, W, CV_8UC3);
  view.depth = cv::Mat(H, W, CV_32FC1);
  view.hits.resize(static_cast<size_t>(W) * static_cast<size_t>(H));
  const Eigen::Matrix3d R = T_w_c.linear();
  const Eigen::Vector3d origin = T_w_c.translation();
  const auto candidates =
      scene.visible_candidates(origin, R.col(2), time_s, options.max_range_m, half_field_of_view(camera));
  const RayCaster caster(scene, origin, time_s, candidates);
  const double pixel_angle = 1.0 / camera.fx;
  std::vector<cv::Vec3f> colour(view.hits.size());

  auto shade_ray = [&](double u, double v, Hit* hit_out) {
    const Eigen::Vector3d d = R * camera.ray(u, v);
    const Hit hit = caster.cast(d);
    if (hit_out) *hit_out = hit;
    return hit.valid() ? scene.shade(hit, d, pixel_angle) : cv::Vec3f(0.5f, 0.5f, 0.5f);
  };

  parallel_rows(H, options.threads, [&](int y) {
    for (int x = 0; x < W; ++x) {
      const size_t i = static_cast<size_t>(y) * W + x;
      colour[i] = shade_ray(x, y, &view.hits[i]);
      view.depth.at<float>(y, x) = view.hits[i].valid() ? static_cast<float>(view.hits[i].t) : 0.0f;
    }
  });
  if (options.antialias) {
    // Silhouettes (a neighbour on another shape, or a depth jump) get 4 rotated-grid sub-samples.
    parallel_rows(H, options.threads, [&](int y) {
      for (int x = 0; x < W; ++x) {
        const size_t i = static_cast<size_t>(y) * W + x;
        bool edge = false;
        for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
          const int nx = x + dx, ny = y + dy;
          if (nx < 0 || ny < 0 || nx >= W || ny >= H) continue;
          const Hit& n = view.hits[static_cast<size_t>(ny) * W + nx];
          if (n.shape != view.hits[i].shape || std::abs(n.t - view.hits[i].t) > 0.05 * view.hits[i].t) edge = true;
        }
        cv::Vec3f c = colour[i];
        if (edge) {
          static constexpr double kOffsets[4][2] = {{-0.375, -0.125}, {0.125, -0.375}, {0.375, 0.125}, {-0.125, 0.375}};
          c = cv::Vec3f(0, 0, 0);
          for (const auto& o : kOffsets) c += shade_ray(x + o[0], y + o[1], nullptr);
          c *= 0.25f;
        }
        view.image.at<cv::Vec3b>(y, x) =
            cv::Vec3b(cv::saturate_cast<uint8_t>(255.0f * c[0]), cv::saturate_cast<uint8_t>(255.0f * c[1]),
                      cv::saturate_cast<uint8_t>(255.0f * c[2]));
      }
    });
  } else {
    for (size_t i = 0; i < colour.size(); ++i) {
      view.image.at<cv::Vec3b>(static_cast<int>(i / W), static_cast<int>(i % W)) =
          cv::Vec3b(cv::saturate_cast<uint8_t>(255.0f * colour[i][0]), cv::saturate_cast<uint8_t>(255.0f * colour[i][1]),
                    cv::saturate_cast<uint8_t>(255.0f * colour[i][2]));
    }
  }
  return view;
}

void ground_truth_flow(const Scene& scene, const CameraModel& camera, const RenderedView& from, double time_to_s,
                       const Eigen::Isometry3d& T_w_c_to, const RenderOptions& options, cv::Mat* flow, cv::Mat* valid) {
  const int W = camera.width, H = camera.height;
  *flow = cv::Mat(H, W, CV_32FC2, cv::Scalar(0, 0));
  *valid = cv::Mat(H, W, CV_8UC1, cv::Scalar(0));
  const Eigen::Isometry3d T_c_w_to = T_w_c_to.inverse();
  const auto candidates = scene.visible_candidates(T_w_c_to.translation(), T_w_c_to.linear().col(2), time_to_s,
                                                   options.max_range_m, half_field_of_view(camera));
  const RayCaster caster(scene, T_w_c_to.translation(), time_to_s, candidates);
  // Shape poses at the target time, once per shape rather than once per pixel.
  std::vector<Eigen::Isometry3d> T_w_o_to;
  for (const auto& s : scene.shapes()) T_w_o_to.push_back(s.pose_at(time_to_s));
  parallel_rows(H, options.threads, [&](int y) {
    for (int x = 0; x < W; ++x) {
      const Hit& hit = from.hits[static_cast<size_t>(y) * W + x];
      if (!hit.valid()) continue;
      const Eigen::Vector3d X_c = T_c_w_to * (T_w_o_to[static_cast<size_t>(hit.shape)] * hit.point_o);
      double u = 0.0, v = 0.0;
      if (!camera.project(X_c, &u, &v)) continue;
      flow->at<cv::Vec2f>(y, x) = cv::Vec2f(static_cast<float>(u - x), static_cast<float>(v - y));
      if (u < -0.5 || v < -0.5 || u >= W - 0.5 || v >= H - 0.5) continue;
      // Occlusion: the first surface on the ray from the other camera must be this point.
      const Eigen::Vector3d d = T_w_c_to.linear() * (X_c / X_c.z());
      const Hit seen = caster.cast(d);
      if (seen.valid() && std::abs(seen.t - X_c.z()) <= 1e-4 * X_c.z()) valid->at<uint8_t>(y, x) = 1;
    }
  });
}

cv::Mat ground_truth_disparity(const RenderedView& left, double fx_times_baseline) {
  cv::Mat disparity(left.depth.size(), CV_32FC1);
  for (int y = 0; y < disparity.rows; ++y) {
    for (int x = 0; x < disparity.cols; ++x) {
      const float z = left.depth.at<float>(y, x);
      disparity.at<float>(y, x) = z > 0.0f ? static_cast<float>(fx_times_baseline / z) : 0.0f;
    }
  }
  return disparity;
}

}  // namespace sfvo::dataset::synthetic
