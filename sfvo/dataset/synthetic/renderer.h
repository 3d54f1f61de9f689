#pragma once

#include "sfvo/dataset/synthetic/scene.h"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <array>
#include <functional>
#include <vector>

namespace sfvo::dataset::synthetic {

/// A pinhole camera with optional radial-tangential distortion (k1, k2, p1, p2; OpenCV's and
/// EuRoC's model). Units: pixels; pixel (0, 0) is the centre of the top-left pixel.
struct CameraModel {
  int width = 0;
  int height = 0;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  std::array<double, 4> distortion{0.0, 0.0, 0.0, 0.0};

  bool distorted() const { return distortion != std::array<double, 4>{0.0, 0.0, 0.0, 0.0}; }
  /// The ray through pixel (u, v) as a camera-frame direction with z = 1 (undistorted by Newton's
  /// method to 1e-12), so that the ray parameter of a hit is its depth.
  Eigen::Vector3d ray(double u, double v) const;
  /// Projects a camera-frame point (z > 0) with distortion; returns false behind the camera.
  bool project(const Eigen::Vector3d& X_c, double* u, double* v) const;
};

struct RenderOptions {
  /// Worker threads over image rows; 0 uses every hardware thread.
  int threads = 0;
  /// Re-render pixels on silhouette edges with 4 sub-pixel rays (the ground truth keeps the centre ray).
  bool antialias = true;
  /// Shapes whose bounding sphere is farther than this are culled.
  double max_range_m = 500.0;
};

/// One rendered view with the per-pixel hits that ground truth is computed from.
struct RenderedView {
  cv::Mat image;          // CV_8UC3 BGR
  cv::Mat depth;          // CV_32FC1 metric z depth of the centre ray, 0 where nothing is hit
  std::vector<Hit> hits;  // row-major, one per pixel (centre rays)
};

/// Ray-casts the scene at `time_s` from a camera at T_w_c.
RenderedView render_view(const Scene& scene, const CameraModel& camera, const Eigen::Isometry3d& T_w_c,
                         double time_s, const RenderOptions& options);

/// Exact optical flow from a rendered view to another time and pose of the same camera: every hit is
/// moved with its shape's motion (static shapes stay), projected, and marked valid only when it lies
/// inside the other image and the ray from the other camera to it meets no nearer surface.
/// Shapes: flow CV_32FC2 (u, v in pixels), valid CV_8UC1.
void ground_truth_flow(const Scene& scene, const CameraModel& camera, const RenderedView& from,
                       double time_to_s, const Eigen::Isometry3d& T_w_c_to, const RenderOptions& options,
                       cv::Mat* flow, cv::Mat* valid);

/// Exact disparity of a rendered view of the left camera of a rectified pair: fx·b / z, and 0 where
/// the centre ray hits nothing. Shape: CV_32FC1 pixels.
cv::Mat ground_truth_disparity(const RenderedView& left, double fx_times_baseline);

/// Runs body(row) for rows [0, rows) on `threads` threads (0 = hardware concurrency).
void parallel_rows(int rows, int threads, const std::function<void(int)>& body);

}  // namespace sfvo::dataset::synthetic
