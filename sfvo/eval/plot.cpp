#include "sfvo/eval/plot.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "sfvo/core/error.h"

namespace sfvo::eval {
namespace {

const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGrid(225, 225, 225);
const cv::Scalar kAxisText(60, 60, 60);
const cv::Scalar kGroundTruth(150, 150, 150);
const cv::Scalar kEstimate(200, 110, 20);  // BGR: a blue that stays distinct from black in print
const cv::Scalar kError(30, 30, 210);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

// A tick spacing of 1, 2 or 5 times a power of ten giving about `target` intervals over `range`.
double nice_step(double range, int target) {
  if (!(range > 0.0)) return 1.0;
  const double raw = range / target;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  const double fraction = raw / power;
  const double nice = fraction < 1.5 ? 1.0 : fraction < 3.5 ? 2.0 : fraction < 7.5 ? 5.0 : 10.0;
  return nice * power;
}

std::string tick_label(double value, double step) {
  char buffer[32];
  // Fixed decimals read best for metres; errors of a near-perfect estimate need exponents.
  if (step < 1e-3 || std::abs(value) >= 1e6) {
    std::snprintf(buffer, sizeof(buffer), "%.3g", std::abs(value) < 1e-3 * step ? 0.0 : value);
    return buffer;
  }
  const int decimals = step >= 1.0 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, std::abs(value) < 1e-12 ? 0.0 : value);
  return buffer;
}

void put_text(cv::Mat& image, const std::string& text, cv::Point at, double scale, const cv::Scalar& color,
              bool centered = false) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, 1, &baseline);
  if (centered) at.x -= size.width / 2;
  cv::putText(image, text, at, kFont, scale, color, 1, cv::LINE_AA);
}

// A rectangle of the image with a linear map from data coordinates (x right, y up).
struct Panel {
  cv::Rect area;
  double x_min, x_max, y_min, y_max;
  cv::Point map(double x, double y) const {
    const double u = area.x + (x - x_min) / (x_max - x_min) * area.width;
    const double v = area.y + area.height - (y - y_min) / (y_max - y_min) * area.height;
    return {static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v))};
  }
};

void draw_axes(cv::Mat& image, const Panel& panel, const std::string& x_label, const std::string& y_label) {
  const double x_step = nice_step(panel.x_max - panel.x_min, 6);
  const double y_step = nice_step(panel.y_max - panel.y_min, 6);
  for (double x = std::ceil(panel.x_min / x_step) * x_step; x <= panel.x_max + 1e-9 * x_step; x += x_step) {
    const cv::Point p = panel.map(x, panel.y_min);
    cv::line(image, {p.x, panel.area.y}, {p.x, panel.area.y + panel.area.height}, kGrid, 1);
    put_text(image, tick_label(x, x_step), {p.x, panel.area.y + panel.area.height + 22}, 0.5, kAxisText, true);
  }
  for (double y = std::ceil(panel.y_min / y_step) * y_step; y <= panel.y_max + 1e-9 * y_step; y += y_step) {
    const cv::Point p = panel.map(panel.x_min, y);
    cv::line(image, {panel.area.x, p.y}, {panel.area.x + panel.area.width, p.y}, kGrid, 1);
    const std::string label = tick_label(y, y_step);
    int baseline = 0;
    const int width = cv::getTextSize(label, kFont, 0.5, 1, &baseline).width;
    put_text(image, label, {panel.area.x - 8 - width, p.y + 5}, 0.5, kAxisText);
  }
  cv::rectangle(image, panel.area, kBlack, 1);
  put_text(image, x_label, {panel.area.x + panel.area.width / 2, panel.area.y + panel.area.height + 48}, 0.6,
           kBlack, true);
  put_text(image, y_label, {panel.area.x - 60, panel.area.y - 12}, 0.6, kBlack);
}

void draw_polyline(cv::Mat& image, const Panel& panel, const std::vector<cv::Point2d>& points,
                   const cv::Scalar& color, int thickness) {
  std::vector<cv::Point> pixels;
  pixels.reserve(points.size());
  for (const cv::Point2d& p : points) pixels.push_back(panel.map(p.x, p.y));
  if (pixels.size() == 1) cv::circle(image, pixels[0], 2, color, cv::FILLED, cv::LINE_AA);
  cv::polylines(image, pixels, false, color, thickness, cv::LINE_AA);
}

void draw_legend(cv::Mat& image, cv::Point at, const std::vector<std::pair<std::string, cv::Scalar>>& entries) {
  int width = 0;
  for (const auto& entry : entries) {
    int baseline = 0;
    width = std::max(width, cv::getTextSize(entry.first, kFont, 0.55, 1, &baseline).width);
  }
  const cv::Rect box(at.x, at.y, width + 60, 12 + 24 * static_cast<int>(entries.size()));
  cv::rectangle(image, box, kWhite, cv::FILLED);
  cv::rectangle(image, box, kAxisText, 1);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const int y = at.y + 20 + 24 * static_cast<int>(i);
    cv::line(image, {at.x + 8, y - 5}, {at.x + 40, y - 5}, entries[i].second, 3, cv::LINE_AA);
    put_text(image, entries[i].first, {at.x + 48, y}, 0.55, kBlack);
  }
}

// Data limits of the top view with equal metres per pixel on both axes and a small margin.
Panel top_view_panel(cv::Rect area, const std::vector<cv::Point2d>& a, const std::vector<cv::Point2d>& b) {
  double x_min = INFINITY, x_max = -INFINITY, y_min = INFINITY, y_max = -INFINITY;
  for (const auto* points : {&a, &b})
    for (const cv::Point2d& p : *points) {
      x_min = std::min(x_min, p.x), x_max = std::max(x_max, p.x);
      y_min = std::min(y_min, p.y), y_max = std::max(y_max, p.y);
    }
  const double metres_per_px =
      1.08 * std::max({(x_max - x_min) / area.width, (y_max - y_min) / area.height, 1e-3 / area.width});
  const double x_mid = 0.5 * (x_min + x_max), y_mid = 0.5 * (y_min + y_max);
  return {area, x_mid - 0.5 * metres_per_px * area.width, x_mid + 0.5 * metres_per_px * area.width,
          y_mid - 0.5 * metres_per_px * area.height, y_mid + 0.5 * metres_per_px * area.height};
}

}  // namespace

void write_evaluation_plot(const std::string& path, const EvaluationResult& result, const PlotOptions& options) {
  const int width = 2 * options.panel_width_px;
  cv::Mat image(options.height_px, width, CV_8UC3, kWhite);
  const int top = 100, bottom = 80, left = 90, right = 30;

  // Top view.
  const bool xz = options.plane == TopViewPlane::kXZ;
  std::vector<cv::Point2d> gt_points, est_points;
  for (std::size_t i = 0; i < result.gt.size(); ++i) {
    const Eigen::Vector3d p = result.gt.position(i), q = result.est_aligned.position(i);
    gt_points.emplace_back(p.x(), xz ? p.z() : p.y());
    est_points.emplace_back(q.x(), xz ? q.z() : q.y());
  }
  const cv::Rect view_area(left, top, options.panel_width_px - left - right, options.height_px - top - bottom);
  const Panel view = top_view_panel(view_area, gt_points, est_points);
  draw_axes(image, view, "x [m]", xz ? "z [m]" : "y [m]");
  // Ground truth wide underneath, estimate thin on top: where they agree both stay visible.
  draw_polyline(image, view, gt_points, kGroundTruth, 4);
  draw_polyline(image, view, est_points, kEstimate, 1);
  if (!gt_points.empty()) cv::circle(image, view.map(gt_points[0].x, gt_points[0].y), 6, kBlack, 2, cv::LINE_AA);
  draw_legend(image, {view_area.x + 10, view_area.y + 10},
              {{"ground truth", kGroundTruth}, {"estimate (" + to_string(result.alignment) + " aligned)", kEstimate}});
  put_text(image, "top view (o = start)", {view_area.x + view_area.width / 2, top - 45}, 0.7, kBlack, true);

  // ATE over the trajectory, against time where there is time, else the pose index.
  const bool timed = result.gt.has_timestamps();
  std::vector<cv::Point2d> error_points;
  double max_error = 0.0;
  for (std::size_t i = 0; i < result.ate_errors_m.size(); ++i) {
    const double x = timed ? result.gt.timestamps_s[i] - result.gt.timestamps_s[0] : static_cast<double>(i);
    error_points.emplace_back(x, result.ate_errors_m[i]);
    max_error = std::max(max_error, result.ate_errors_m[i]);
  }
  const cv::Rect error_area(options.panel_width_px + left, top, options.panel_width_px - left - right,
                            options.height_px - top - bottom);
  const double x_end = error_points.size() > 1 ? error_points.back().x : 1.0;
  const Panel errors{error_area, 0.0, x_end > 0.0 ? x_end : 1.0, 0.0, max_error > 0.0 ? 1.05 * max_error : 1.0};
  draw_axes(image, errors, timed ? "time [s]" : "pose index", "ATE [m]");
  const double rmse = result.ate_m.rmse;
  cv::line(image, errors.map(errors.x_min, rmse), errors.map(errors.x_max, rmse), kEstimate, 1, cv::LINE_AA);
  draw_polyline(image, errors, error_points, kError, 1);
  char rmse_text[64];
  std::snprintf(rmse_text, sizeof(rmse_text), "rmse %.4g m", rmse);
  draw_legend(image, {error_area.x + 10, error_area.y + 10}, {{"translation error", kError}, {rmse_text, kEstimate}});
  put_text(image, "absolute trajectory error", {error_area.x + error_area.width / 2, top - 45}, 0.7, kBlack, true);

  if (!options.title.empty()) put_text(image, options.title, {width / 2, 28}, 0.65, kBlack, true);

  bool written = false;
  try {
    written = cv::imwrite(path, image);
  } catch (const cv::Exception& error) {
    throw_input_error(path, std::string("cannot write the plot: ") + error.what());
  }
  if (!written) throw_input_error(path, "cannot write the plot (is the extension .png and the folder there?)");
}

}  // namespace sfvo::eval
