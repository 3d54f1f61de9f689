#include "sfvo/dataset/synthetic/renderer.h"
#include "sfvo/dataset/synthetic/scene.h"
#include "sfvo/dataset/synthetic/texture.h"

#include <catch2/catch.hpp>

#include <cmath>

using namespace sfvo::dataset::synthetic;

namespace {

std::shared_ptr<const TextureBank> procedural_bank() {
  return std::make_shared<const TextureBank>(std::vector<std::string>{}, 3, 4);
}

CameraModel pinhole(int w, int h) {
  CameraModel c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = 100.0;
  c.cx = (w - 1) / 2.0;
  c.cy = (h - 1) / 2.0;
  return c;
}

}  // namespace

TEST_CASE("distorted camera rays and projections are inverse to each other", "[dataset][renderer]") {
  CameraModel c = pinhole(752, 480);
  c.fx = 458.654;
  c.fy = 457.296;
  c.cx = 367.215;
  c.cy = 248.375;
  c.distortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  double worst = 0.0;
  for (double v = -0.5; v <= 479.5; v += 23.9) {
    for (double u = -0.5; u <= 751.5; u += 31.3) {
      const Eigen::Vector3d ray = c.ray(u, v);
      CHECK(ray.z() == 1.0);
      double pu = 0.0, pv = 0.0;
      REQUIRE(c.project(3.7 * ray, &pu, &pv));
      worst = std::max(worst, std::hypot(pu - u, pv - v));
    }
  }
  CHECK(worst < 1e-8);
  // The corners are pulled in by the barrel distortion: their rays point farther out than a pinhole's.
  CHECK(std::abs(c.ray(-0.5, -0.5).x()) > std::abs((-0.5 - c.cx) / c.fx) * 1.1);
}

TEST_CASE("flow is invalid exactly where a nearer object hides the point in the other frame", "[dataset][renderer]") {
  Scene scene(procedural_bank());
  Shape wall;  // a wall 10 m ahead
  wall.kind = Shape::Kind::kBox;
  wall.T_w_o.translation() = Eigen::Vector3d(0.0, 0.0, 10.5);
  wall.half_extents_m = Eigen::Vector3d(50.0, 50.0, 0.5);
  scene.add(wall);
  Shape pole;  // a box 3 m ahead, 0.4 m wide
  pole.kind = Shape::Kind::kBox;
  pole.T_w_o.translation() = Eigen::Vector3d(0.0, 0.0, 3.0);
  pole.half_extents_m = Eigen::Vector3d(0.2, 5.0, 0.2);
  scene.add(pole);
  const CameraModel camera = pinhole(120, 40);
  RenderOptions options;
  options.threads = 1;
  Eigen::Isometry3d T_w_a = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();
  T_w_b.translation().x() = 0.3;  // the camera moves right by 0.3 m
  const RenderedView a = render_view(scene, camera, T_w_a, 0.0, options);
  cv::Mat flow, valid;
  ground_truth_flow(scene, camera, a, 0.0, T_w_b, options, &flow, &valid);
  const int y = 20;
  long occluded = 0, checked = 0;
  for (int x = 0; x < camera.width; ++x) {
    const auto& hit = a.hits[static_cast<size_t>(y) * camera.width + x];
    const double z = hit.t;
    // Analytic: the point's x in camera b, and whether the pole (world |x| <= 0.2, i.e. x_b in
    // [-0.5, -0.1], at z in [2.8, 3.2]) lies on the segment from camera b to it.
    const double X = z * (x - camera.cx) / camera.fx - 0.3;
    const double u_b = camera.fx * X / z + camera.cx;
    if (u_b < -0.5 || u_b >= camera.width - 0.5) {
      CHECK(valid.at<uint8_t>(y, x) == 0);
      continue;
    }
    bool hidden = false;
    if (hit.shape == 0) {
      for (const double zp : {2.8, 3.2}) {
        const double x_at = X * zp / z;
        if (x_at > -0.5 + 1e-3 && x_at < -0.1 - 1e-3) hidden = true;
      }
    }
    const bool ambiguous = hit.shape == 0 && [&] {
      for (const double zp : {2.8, 3.2}) {
        const double x_at = X * zp / z;
        if (std::abs(x_at + 0.5) < 2e-3 || std::abs(x_at + 0.1) < 2e-3) return true;
      }
      return false;
    }();
    if (ambiguous) continue;
    ++checked;
    if (hidden) ++occluded;
    CHECK(valid.at<uint8_t>(y, x) == (hidden ? 0 : 1));
    // Static scene: the flow is the analytic reprojection.
    CHECK(flow.at<cv::Vec2f>(y, x)[0] == Approx(u_b - x).margin(1e-4));
  }
  CHECK(occluded >= 3);
  CHECK(checked > 80);
}
