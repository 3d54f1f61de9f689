#include "sfvo/model/unimatch/visualize.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <array>
#include <cmath>
#include <vector>

#include "sfvo/core/error.h"

namespace sfvo::unimatch {
namespace {

// The 55-colour Middlebury wheel (Baker et al. 2011): RY 15, YG 6, GC 4, CB 11, BM 13, MR 6.
std::vector<std::array<float, 3>> make_color_wheel() {
  std::vector<std::array<float, 3>> wheel;
  auto ramp = [&](int n, auto color) {
    for (int i = 0; i < n; ++i) wheel.push_back(color(static_cast<float>(i) / n));
  };
  ramp(15, [](float t) { return std::array<float, 3>{1, t, 0}; });
  ramp(6, [](float t) { return std::array<float, 3>{1 - t, 1, 0}; });
  ramp(4, [](float t) { return std::array<float, 3>{0, 1, t}; });
  ramp(11, [](float t) { return std::array<float, 3>{0, 1 - t, 1}; });
  ramp(13, [](float t) { return std::array<float, 3>{t, 0, 1}; });
  ramp(6, [](float t) { return std::array<float, 3>{1, 0, 1 - t}; });
  return wheel;
}

}  // namespace

torch::Tensor flow_to_color(const torch::Tensor& flow) {
  TORCH_CHECK(flow.dim() == 3 && flow.size(0) == 2, "flow_to_color: expected [2, H, W], got ", flow.sizes());
  const auto f = flow.to(torch::kCPU, torch::kFloat32).contiguous();
  const int64_t h = f.size(1), w = f.size(2);
  const float* u = f.data_ptr<float>();
  const float* v = u + h * w;
  float max_radius = 1e-6f;
  for (int64_t i = 0; i < h * w; ++i) {
    const float r = std::hypot(u[i], v[i]);
    if (std::isfinite(r)) max_radius = std::max(max_radius, r);
  }
  static const auto wheel = make_color_wheel();
  const int n = static_cast<int>(wheel.size());
  auto rgb = torch::zeros({h, w, 3}, torch::kUInt8);
  uint8_t* out = rgb.data_ptr<uint8_t>();
  for (int64_t i = 0; i < h * w; ++i) {
    const float du = u[i] / max_radius, dv = v[i] / max_radius;
    if (!std::isfinite(du) || !std::isfinite(dv)) continue;  // black
    const float radius = std::min(1.0f, std::hypot(du, dv));
    const float angle = std::atan2(-dv, -du) / static_cast<float>(M_PI);  // [-1, 1]
    const float position = (angle + 1) / 2 * (n - 1);
    const int k0 = static_cast<int>(std::floor(position)) % n, k1 = (k0 + 1) % n;
    const float t = position - std::floor(position);
    for (int c = 0; c < 3; ++c) {
      const float color = (1 - t) * wheel[k0][c] + t * wheel[k1][c];
      out[3 * i + c] = static_cast<uint8_t>(std::lround(255 * (1 - radius * (1 - color))));
    }
  }
  return rgb;
}

torch::Tensor disparity_to_color(const torch::Tensor& disparity) {
  TORCH_CHECK(disparity.dim() == 3 && disparity.size(0) == 1, "disparity_to_color: expected [1, H, W], got ",
              disparity.sizes());
  auto d = disparity[0].to(torch::kCPU, torch::kFloat32);
  d = torch::where(torch::isfinite(d), d, torch::zeros_like(d)).clamp_min(0);
  const float max_value = std::max(d.max().item<float>(), 1e-6f);
  const auto gray = (d / max_value * 255).round().to(torch::kUInt8).contiguous();
  cv::Mat gray_mat(static_cast<int>(gray.size(0)), static_cast<int>(gray.size(1)), CV_8UC1, gray.data_ptr<uint8_t>());
  cv::Mat bgr, rgb;
  cv::applyColorMap(gray_mat, bgr, cv::COLORMAP_INFERNO);
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return torch::from_blob(rgb.data, {rgb.rows, rgb.cols, 3}, torch::kUInt8).clone();
}

void write_rgb_image(const std::string& path, const torch::Tensor& rgb) {
  TORCH_CHECK(rgb.dim() == 3 && rgb.size(2) == 3 && rgb.scalar_type() == torch::kUInt8,
              "write_rgb_image: expected [H, W, 3] uint8, got ", rgb.sizes());
  auto contiguous = rgb.contiguous();
  cv::Mat rgb_mat(static_cast<int>(rgb.size(0)), static_cast<int>(rgb.size(1)), CV_8UC3, contiguous.data_ptr<uint8_t>());
  cv::Mat bgr;
  cv::cvtColor(rgb_mat, bgr, cv::COLOR_RGB2BGR);
  bool ok = false;
  try {
    ok = cv::imwrite(path, bgr);
  } catch (const cv::Exception& error) {
    throw_input_error(path, std::string("expected a writable image path, got: ") + error.what());
  }
  if (!ok) throw_input_error(path, "expected a writable image path with a known extension (.png, .jpg), got a failed write");
}

}  // namespace sfvo::unimatch
