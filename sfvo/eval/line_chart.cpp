#include "sfvo/eval/line_chart.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "sfvo/core/atomic_file.h"
#include "sfvo/core/error.h"

namespace sfvo::eval {
namespace {

// About `count` round ticks (1, 2 or 5 times a power of ten) covering [lo, hi].
std::vector<double> round_ticks(double lo, double hi, int count) {
  const double raw = (hi - lo) / count;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double factor : {1.0, 2.0, 5.0, 10.0}) {
    if (factor * magnitude >= raw) {
      step = factor * magnitude;
      break;
    }
  }
  std::vector<double> ticks;
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) ticks.push_back(v);
  return ticks;
}

std::string format_tick(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", std::abs(v) < 1e-12 ? 0.0 : v);
  return text;
}

}  // namespace

cv::Mat draw_line_chart(const std::vector<LineSeries>& series, const LineChartOptions& options) {
  const int width = options.width_px, height = options.height_px;
  const int left = 80, right = 20, top = 45, bottom = 60;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Rect plot(left, top, width - left - right, height - top - bottom);
  auto usable = [&](double x, double y) { return std::isfinite(x) && std::isfinite(y) && (!options.log_y || y > 0); };
  auto axis_y = [&](double y) { return options.log_y ? std::log10(y) : y; };

  double x_lo = 1e300, x_hi = -1e300, y_lo = 1e300, y_hi = -1e300;
  for (const auto& s : series) {
    for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!usable(s.x[i], s.y[i])) continue;
      x_lo = std::min(x_lo, s.x[i]);
      x_hi = std::max(x_hi, s.x[i]);
      y_lo = std::min(y_lo, axis_y(s.y[i]));
      y_hi = std::max(y_hi, axis_y(s.y[i]));
    }
  }
  if (x_lo > x_hi) x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;
  if (x_hi - x_lo < 1e-12) x_hi = x_lo + 1;
  if (options.log_y) {
    y_lo = std::floor(y_lo), y_hi = std::ceil(y_hi);
  } else {
    const double pad = 0.05 * std::max(y_hi - y_lo, 1e-12);
    y_lo = std::min(0.0, y_lo - pad), y_hi += pad;
  }
  if (y_hi - y_lo < 1e-12) y_hi = y_lo + 1;
  auto to_pixel = [&](double x, double y) {
    const double u = (x - x_lo) / (x_hi - x_lo), v = (axis_y(y) - y_lo) / (y_hi - y_lo);
    return cv::Point(plot.x + static_cast<int>(std::lround(u * plot.width)),
                     plot.y + plot.height - static_cast<int>(std::lround(v * plot.height)));
  };

  const cv::Scalar grid(225, 225, 225), axis(60, 60, 60);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  std::vector<double> y_ticks;
  if (options.log_y) {
    for (double e = y_lo; e <= y_hi + 1e-9; e += 1) y_ticks.push_back(std::pow(10.0, e));
  } else {
    y_ticks = round_ticks(y_lo, y_hi, 5);
  }
  for (double v : y_ticks) {
    const int y = to_pixel(x_lo, v).y;
    cv::line(image, {plot.x, y}, {plot.x + plot.width, y}, grid, 1);
    const std::string label = format_tick(v);
    cv::putText(image, label, {plot.x - 10 - 9 * static_cast<int>(label.size()), y + 5}, font, 0.45, axis, 1, cv::LINE_AA);
  }
  for (double v : round_ticks(x_lo, x_hi, 6)) {
    const int x = to_pixel(v, options.log_y ? std::pow(10.0, y_lo) : y_lo).x;
    cv::line(image, {x, plot.y}, {x, plot.y + plot.height}, grid, 1);
    const std::string label = format_tick(v);
    cv::putText(image, label, {x - 4 * static_cast<int>(label.size()), plot.y + plot.height + 20}, font, 0.45, axis, 1,
                cv::LINE_AA);
  }
  cv::rectangle(image, plot, axis, 1);
  int baseline = 0;
  const auto centred = [&](const std::string& text, int y, double scale) {
    const cv::Size size = cv::getTextSize(text, font, scale, 1, &baseline);
    cv::putText(image, text, {plot.x + (plot.width - size.width) / 2, y}, font, scale, {0, 0, 0}, 1, cv::LINE_AA);
  };
  centred(options.title, 28, 0.6);
  centred(options.x_label, height - 15, 0.5);
  cv::putText(image, options.y_label + (options.log_y ? " (log)" : ""), {8, top - 8}, font, 0.45, axis, 1, cv::LINE_AA);

  const std::vector<cv::Scalar> palette = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44}, {40, 39, 214}, {189, 103, 148}};
  for (size_t c = 0; c < series.size(); ++c) {
    const auto& s = series[c];
    const cv::Scalar color = palette[c % palette.size()];
    std::vector<cv::Point> points;
    for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (usable(s.x[i], s.y[i])) points.push_back(to_pixel(s.x[i], s.y[i]));
    }
    if (points.size() > 1) cv::polylines(image, points, false, color, 2, cv::LINE_AA);
    for (const auto& p : points) cv::circle(image, p, 2, color, -1, cv::LINE_AA);
    const int y = plot.y + 20 + 20 * static_cast<int>(c);
    cv::line(image, {plot.x + plot.width - 190, y - 5}, {plot.x + plot.width - 160, y - 5}, color, 2, cv::LINE_AA);
    cv::putText(image, s.name, {plot.x + plot.width - 152, y}, font, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
  }
  return image;
}

void write_png(const std::string& path, const std::vector<cv::Mat>& panels) {
  if (panels.empty()) throw_input_error(path, "no image to write");
  // hconcat needs one height and one type: pad with white, gray to BGR.
  int rows = 0;
  for (const auto& p : panels) rows = std::max(rows, p.rows);
  std::vector<cv::Mat> row;
  for (const auto& p : panels) {
    cv::Mat bgr = p.channels() == 1 ? cv::Mat() : p;
    if (p.channels() == 1) cv::cvtColor(p, bgr, cv::COLOR_GRAY2BGR);
    cv::Mat padded;
    cv::copyMakeBorder(bgr, padded, 0, rows - bgr.rows, 0, 0, cv::BORDER_CONSTANT, cv::Scalar(255, 255, 255));
    row.push_back(padded);
  }
  cv::Mat joined;
  cv::hconcat(row, joined);
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", joined, png)) throw_input_error(path, "cannot encode the image as PNG");
  write_file_atomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  });
}

}  // namespace sfvo::eval
