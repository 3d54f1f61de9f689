#include "sfvo/training/training_log.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include "sfvo/core/atomic_file.h"
#include "sfvo/core/error.h"

namespace sfvo::training {
namespace {

using Json = nlohmann::ordered_json;

Json finite_or_null(double value) { return std::isfinite(value) ? Json(value) : Json(nullptr); }
double number_of(const Json& value) {
  return value.is_number() ? value.get<double>() : std::numeric_limits<double>::quiet_NaN();
}

Json to_json(const StepRecord& r) {
  Json j;
  j["type"] = "train";
  j["iteration"] = r.iteration;
  j["step"] = r.step;
  j["epoch"] = r.epoch;
  j["total"] = finite_or_null(r.total);
  j["terms"] = Json::object();
  for (const auto& [name, value] : r.terms) j["terms"][name] = finite_or_null(value);
  j["lr"] = r.lr;
  j["grad_norm"] = finite_or_null(r.grad_norm);
  j["samples_per_s"] = r.samples_per_s;
  j["skipped"] = r.skipped;
  if (r.skipped) j["skip_reason"] = r.skip_reason;
  return j;
}

}  // namespace

StepRecord parse_step_record(const std::string& line, const std::string& source) {
  try {
    const Json j = Json::parse(line);
    StepRecord r;
    r.iteration = j.at("iteration").get<int64_t>();
    r.step = j.at("step").get<int64_t>();
    r.epoch = j.at("epoch").get<int64_t>();
    r.total = number_of(j.at("total"));
    for (const auto& item : j.at("terms").items()) r.terms.emplace_back(item.key(), number_of(item.value()));
    r.lr = j.at("lr").get<double>();
    r.grad_norm = number_of(j.at("grad_norm"));
    r.samples_per_s = j.at("samples_per_s").get<double>();
    r.skipped = j.at("skipped").get<bool>();
    if (j.contains("skip_reason")) r.skip_reason = j["skip_reason"].get<std::string>();
    return r;
  } catch (const nlohmann::json::exception& error) {
    throw_input_error(source, std::string("expected a train log record, got an error: ") + error.what());
  }
}

TrainingLog::TrainingLog(const std::string& path, int64_t keep_lines) : path_(path) {
  if (keep_lines >= 0 && std::filesystem::exists(path)) {
    std::ifstream in(path);
    std::string kept, line;
    while (lines_ < keep_lines && std::getline(in, line)) {
      ++lines_;
      kept += line + "\n";
      if (line.find("\"type\":\"train\"") != std::string::npos) {
        records_.push_back(parse_step_record(line, path + ":" + std::to_string(lines_)));
      }
    }
    if (lines_ < keep_lines) {
      throw_input_error(path, "expected at least " + std::to_string(keep_lines) + " lines (as when the checkpoint was written), got " +
                                  std::to_string(lines_));
    }
    write_file_atomically(path, [&](std::ostream& out) { out << kept; });
  } else if (keep_lines < 0) {
    std::ofstream truncate(path, std::ios::trunc);
  }
  out_.open(path, std::ios::app);
  if (!out_) throw_input_error(path, "cannot open the training log for writing");
}

void TrainingLog::write(const StepRecord& record) {
  records_.push_back(record);
  out_ << to_json(record).dump() << '\n';
  out_.flush();
  ++lines_;
}

void TrainingLog::write_validation(int64_t epoch, int64_t step, const std::vector<std::pair<std::string, double>>& metrics) {
  Json j;
  j["type"] = "validation";
  j["epoch"] = epoch;
  j["step"] = step;
  j["metrics"] = Json::object();
  for (const auto& [name, value] : metrics) j["metrics"][name] = finite_or_null(value);
  out_ << j.dump() << '\n';
  out_.flush();
  ++lines_;
}

void write_loss_plot(const std::string& path, const std::vector<StepRecord>& records, const std::string& title) {
  const int width = 1200, height = 700;
  const int left = 90, right = 230, top = 50, bottom = 70;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Rect plot(left, top, width - left - right, height - top - bottom);

  // Curves: total first, then the terms in their logged order.
  std::vector<std::string> names = {"total"};
  std::map<std::string, std::vector<cv::Point2d>> curves;
  std::vector<int64_t> skipped_steps;
  for (const auto& r : records) {
    if (r.skipped) {
      skipped_steps.push_back(r.step);
      continue;
    }
    curves["total"].emplace_back(static_cast<double>(r.step), r.total);
    for (const auto& [name, value] : r.terms) {
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
      curves[name].emplace_back(static_cast<double>(r.step), value);
    }
  }
  double x_min = 0, x_max = 1, y_min = 1e300, y_max = -1e300;
  for (const auto& r : records) x_max = std::max(x_max, static_cast<double>(r.step));
  for (const auto& [name, points] : curves) {
    for (const auto& p : points) {
      if (std::isfinite(p.y) && p.y > 0) {
        y_min = std::min(y_min, p.y);
        y_max = std::max(y_max, p.y);
      }
    }
  }
  if (y_min > y_max) y_min = 0.1, y_max = 10;
  double log_lo = std::floor(std::log10(y_min)), log_hi = std::ceil(std::log10(y_max));
  if (log_hi <= log_lo) log_hi = log_lo + 1;
  auto to_pixel = [&](double x, double y) {
    const double u = (x - x_min) / (x_max - x_min);
    const double v = (std::log10(y) - log_lo) / (log_hi - log_lo);
    return cv::Point(plot.x + static_cast<int>(std::lround(u * plot.width)),
                     plot.y + plot.height - static_cast<int>(std::lround(v * plot.height)));
  };
  const cv::Scalar grid(225, 225, 225), axis(60, 60, 60);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  for (double e = log_lo; e <= log_hi; e += 1) {
    const int y = to_pixel(x_min, std::pow(10.0, e)).y;
    cv::line(image, {plot.x, y}, {plot.x + plot.width, y}, grid, 1);
    char label[32];
    std::snprintf(label, sizeof(label), "1e%+d", static_cast<int>(e));
    cv::putText(image, label, {8, y + 5}, font, 0.5, axis, 1, cv::LINE_AA);
  }
  // Round step ticks (1, 2 or 5 times a power of ten), about six of them.
  const double raw_tick = (x_max - x_min) / 6.0;
  const double magnitude = std::pow(10.0, std::floor(std::log10(std::max(raw_tick, 1.0))));
  double tick = magnitude;
  for (double factor : {1.0, 2.0, 5.0, 10.0}) {
    if (factor * magnitude >= raw_tick) {
      tick = factor * magnitude;
      break;
    }
  }
  for (double step = 0; step <= x_max + 1e-9; step += tick) {
    const int x = to_pixel(step, 1).x;
    cv::line(image, {x, plot.y}, {x, plot.y + plot.height}, grid, 1);
    const std::string label = std::to_string(static_cast<int64_t>(std::lround(step)));
    cv::putText(image, label, {x - 4 * static_cast<int>(label.size()), plot.y + plot.height + 22}, font, 0.5, axis, 1, cv::LINE_AA);
  }
  cv::rectangle(image, plot, axis, 1);
  cv::putText(image, "optimizer step", {plot.x + plot.width / 2 - 60, height - 20}, font, 0.6, axis, 1, cv::LINE_AA);
  cv::putText(image, "loss (log)", {8, top - 18}, font, 0.55, axis, 1, cv::LINE_AA);
  const std::string heading = title.empty() ? std::string("training loss") : title;
  int baseline = 0;
  const cv::Size heading_size = cv::getTextSize(heading, font, 0.7, 1, &baseline);
  cv::putText(image, heading, {plot.x + (plot.width - heading_size.width) / 2, 30}, font, 0.7, {0, 0, 0}, 1, cv::LINE_AA);

  // Tableau-like palette (BGR), total in black.
  const std::vector<cv::Scalar> palette = {{0, 0, 0},        {180, 119, 31}, {14, 127, 255}, {44, 160, 44},
                                           {40, 39, 214},   {189, 103, 148}, {75, 86, 140},  {194, 119, 227},
                                           {127, 127, 127}, {34, 189, 188},  {207, 190, 23}};
  for (size_t c = 0; c < names.size(); ++c) {
    const auto& points = curves[names[c]];
    const cv::Scalar color = palette[c % palette.size()];
    // A moving average over ~1% of the run keeps a noisy curve readable; the raw curve is drawn faint.
    const size_t window = std::max<size_t>(1, points.size() / 100);
    std::vector<cv::Point> raw, smooth;
    double sum = 0;
    size_t count = 0;
    std::vector<double> values;
    for (size_t i = 0; i < points.size(); ++i) {
      const double y = points[i].y;
      if (!(std::isfinite(y) && y > 0)) continue;
      raw.push_back(to_pixel(points[i].x, y));
      values.push_back(y);
      sum += y;
      ++count;
      if (values.size() > window) {
        sum -= values[values.size() - window - 1];
        --count;
      }
      smooth.push_back(to_pixel(points[i].x, sum / static_cast<double>(count)));
    }
    if (window > 1 && raw.size() > 1) {
      cv::Mat faint = image.clone();
      cv::polylines(faint, raw, false, color, 1, cv::LINE_AA);
      cv::addWeighted(faint, 0.25, image, 0.75, 0, image);
    }
    if (smooth.size() > 1) cv::polylines(image, smooth, false, color, c == 0 ? 2 : 1, cv::LINE_AA);
    if (smooth.size() == 1) cv::circle(image, smooth[0], 3, color, -1, cv::LINE_AA);
    const int y = top + 20 + static_cast<int>(c) * 24;
    cv::line(image, {width - right + 15, y - 5}, {width - right + 45, y - 5}, color, 2, cv::LINE_AA);
    char label[96];
    std::snprintf(label, sizeof(label), "%s %.4g", names[c].c_str(), values.empty() ? 0.0 : values.back());
    cv::putText(image, label, {width - right + 52, y}, font, 0.5, {0, 0, 0}, 1, cv::LINE_AA);
  }
  for (int64_t s : skipped_steps) {
    const int x = to_pixel(static_cast<double>(s), 1).x;
    cv::line(image, {x, plot.y + plot.height - 8}, {x, plot.y + plot.height}, {0, 0, 220}, 2);
  }
  if (!skipped_steps.empty()) {
    const int y = top + 20 + static_cast<int>(names.size()) * 24;
    cv::line(image, {width - right + 28, y - 12}, {width - right + 28, y}, {0, 0, 220}, 2);
    cv::putText(image, "skipped (" + std::to_string(skipped_steps.size()) + ")", {width - right + 52, y}, font, 0.5,
                {0, 0, 0}, 1, cv::LINE_AA);
  }
  std::vector<uchar> png;
  if (!cv::imencode(".png", image, png)) throw_input_error(path, "cannot encode the loss plot as PNG");
  write_file_atomically(path, [&](std::ostream& out) { out.write(reinterpret_cast<const char*>(png.data()), png.size()); });
}

}  // namespace sfvo::training
