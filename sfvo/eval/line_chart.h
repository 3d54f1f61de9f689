#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace sfvo::eval {

/// One named curve of a line chart.
struct LineSeries {
  std::string name;
  std::vector<double> x, y;
};

struct LineChartOptions {
  std::string title, x_label, y_label;
  bool log_y = false;  ///< log10 axis; non-positive values are left out
  int width_px = 720;
  int height_px = 480;
};

/// Draws the series (with a legend) as a BGR image; non-finite points are left out.
cv::Mat draw_line_chart(const std::vector<LineSeries>& series, const LineChartOptions& options);

/// Writes panels side by side as one PNG, atomically. Throws InputError naming the path when the
/// image cannot be encoded or written.
void write_png(const std::string& path, const std::vector<cv::Mat>& panels);

}  // namespace sfvo::eval
