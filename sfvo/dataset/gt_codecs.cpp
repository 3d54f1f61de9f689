#include "sfvo/dataset/gt_codecs.h"

#include "sfvo/core/error.h"
#include "sfvo/core/npy.h"

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace sfvo::dataset {
namespace {

void check_same_size(const std::string& path, const cv::Mat& values, const cv::Mat& valid) {
  if (valid.empty()) return;
  if (valid.size() != values.size() || valid.type() != CV_8UC1) {
    throw_input_error(path, 0, "a CV_8UC1 valid mask of size " + std::to_string(values.cols) + "x" +
                                   std::to_string(values.rows),
                      std::to_string(valid.cols) + "x" + std::to_string(valid.rows) + " of type " +
                          std::to_string(valid.type()));
  }
}

void write_png16(const std::string& path, const cv::Mat& image) {
  // Written beside the target and renamed, so a reader never sees half a PNG.
  const std::string tmp = path + ".tmp.png";  // keeps the .png extension for imwrite
  bool ok = false;
  try {
    ok = cv::imwrite(tmp, image);
  } catch (const cv::Exception& e) {
    throw_input_error(path, std::string("cannot write PNG: ") + e.what());
  }
  if (!ok) throw_input_error(path, "cannot write PNG");
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw_input_error(path, "cannot rename " + tmp + ": " + ec.message());
}

cv::Mat read_png16(const std::string& path, int channels) {
  if (!std::filesystem::is_regular_file(path)) throw_input_error(path, "file not found");
  cv::Mat image = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (image.empty()) throw_input_error(path, 0, "a readable PNG", "an undecodable file");
  if (image.depth() != CV_16U || image.channels() != channels) {
    throw_input_error(path, 0, "a 16-bit PNG with " + std::to_string(channels) + " channel(s)",
                      std::to_string(image.elemSize1() * 8) + "-bit with " + std::to_string(image.channels()));
  }
  return image;
}

}  // namespace

void write_disparity_png(const std::string& path, const cv::Mat& disparity, const cv::Mat& valid) {
  if (disparity.type() != CV_32FC1) throw_input_error(path, 0, "CV_32FC1 disparity", std::to_string(disparity.type()));
  check_same_size(path, disparity, valid);
  cv::Mat out(disparity.size(), CV_16UC1);
  for (int y = 0; y < disparity.rows; ++y) {
    const float* d = disparity.ptr<float>(y);
    const uint8_t* m = valid.empty() ? nullptr : valid.ptr<uint8_t>(y);
    uint16_t* o = out.ptr<uint16_t>(y);
    for (int x = 0; x < disparity.cols; ++x) {
      const bool ok = (m == nullptr || m[x] != 0) && std::isfinite(d[x]) && d[x] > 0.0f;
      // Disparities that would round to 0 (invalid) are stored as the smallest valid code.
      o[x] = ok ? static_cast<uint16_t>(std::clamp(std::lround(d[x] * 256.0), 1L, 65535L)) : 0;
    }
  }
  write_png16(path, out);
}

DenseField read_disparity_png(const std::string& path) {
  const cv::Mat image = read_png16(path, 1);
  DenseField field{cv::Mat(image.size(), CV_32FC1), cv::Mat(image.size(), CV_8UC1)};
  for (int y = 0; y < image.rows; ++y) {
    const uint16_t* p = image.ptr<uint16_t>(y);
    float* d = field.values.ptr<float>(y);
    uint8_t* m = field.valid.ptr<uint8_t>(y);
    for (int x = 0; x < image.cols; ++x) {
      d[x] = static_cast<float>(p[x]) / 256.0f;
      m[x] = p[x] > 0 ? 1 : 0;
    }
  }
  return field;
}

void write_flow_png(const std::string& path, const cv::Mat& flow, const cv::Mat& valid) {
  if (flow.type() != CV_32FC2) throw_input_error(path, 0, "CV_32FC2 flow", std::to_string(flow.type()));
  check_same_size(path, flow, valid);
  // OpenCV stores BGR: the KITTI R channel (u) goes to index 2, valid (B) to index 0.
  cv::Mat out(flow.size(), CV_16UC3);
  for (int y = 0; y < flow.rows; ++y) {
    const cv::Vec2f* f = flow.ptr<cv::Vec2f>(y);
    const uint8_t* m = valid.empty() ? nullptr : valid.ptr<uint8_t>(y);
    cv::Vec3w* o = out.ptr<cv::Vec3w>(y);
    for (int x = 0; x < flow.cols; ++x) {
      const double u = f[x][0] * 64.0 + 32768.0;
      const double v = f[x][1] * 64.0 + 32768.0;
      const bool ok = (m == nullptr || m[x] != 0) && std::isfinite(u) && std::isfinite(v) && u >= 0.0 &&
                      u <= 65535.0 && v >= 0.0 && v <= 65535.0;
      o[x] = ok ? cv::Vec3w(1, static_cast<uint16_t>(std::lround(v)), static_cast<uint16_t>(std::lround(u)))
                : cv::Vec3w(0, 32768, 32768);
    }
  }
  write_png16(path, out);
}

DenseField read_flow_png(const std::string& path) {
  const cv::Mat image = read_png16(path, 3);
  DenseField field{cv::Mat(image.size(), CV_32FC2), cv::Mat(image.size(), CV_8UC1)};
  for (int y = 0; y < image.rows; ++y) {
    const cv::Vec3w* p = image.ptr<cv::Vec3w>(y);
    cv::Vec2f* f = field.values.ptr<cv::Vec2f>(y);
    uint8_t* m = field.valid.ptr<uint8_t>(y);
    for (int x = 0; x < image.cols; ++x) {
      const bool ok = p[x][0] > 0;
      m[x] = ok ? 1 : 0;
      f[x] = ok ? cv::Vec2f((static_cast<float>(p[x][2]) - 32768.0f) / 64.0f,
                            (static_cast<float>(p[x][1]) - 32768.0f) / 64.0f)
                : cv::Vec2f(0.0f, 0.0f);
    }
  }
  return field;
}

void write_depth_npy(const std::string& path, const cv::Mat& depth) {
  if (depth.type() != CV_32FC1) throw_input_error(path, 0, "CV_32FC1 depth", std::to_string(depth.type()));
  cv::Mat contiguous = depth.isContinuous() ? depth : depth.clone();
  const torch::Tensor tensor =
      torch::from_blob(contiguous.data, {contiguous.rows, contiguous.cols}, torch::kFloat32);  // [H, W]
  write_npy(path, tensor);
}

namespace {

cv::Mat read_pfm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_input_error(path, "file not found");
  std::string magic;
  int width = 0, height = 0;
  double scale = 0.0;
  in >> magic >> width >> height >> scale;
  if (!in || magic != "Pf") throw_input_error(path, 1, "a one-channel PFM header 'Pf W H scale'", "'" + magic + "'");
  if (width <= 0 || height <= 0 || width > 65536 || height > 65536 || scale == 0.0) {
    throw_input_error(path, 2, "positive width/height and a non-zero scale",
                      std::to_string(width) + "x" + std::to_string(height) + " scale " + std::to_string(scale));
  }
  in.get();  // the single whitespace byte after the scale
  cv::Mat depth(height, width, CV_32FC1);
  in.read(reinterpret_cast<char*>(depth.data), static_cast<std::streamsize>(depth.total() * sizeof(float)));
  if (!in) throw_input_error(path, "truncated PFM data: expected " + std::to_string(depth.total()) + " floats");
  const bool file_little_endian = scale < 0.0;
  if (!file_little_endian) {
    for (size_t i = 0; i < depth.total(); ++i) {
      auto* b = reinterpret_cast<uint8_t*>(depth.ptr<float>() + i);
      std::swap(b[0], b[3]);
      std::swap(b[1], b[2]);
    }
  }
  cv::flip(depth, depth, 0);  // PFM rows run bottom to top
  return depth;
}

}  // namespace

DenseField read_depth(const std::string& path) {
  cv::Mat depth;
  if (std::filesystem::path(path).extension() == ".pfm") {
    depth = read_pfm(path);
  } else {
    if (!std::filesystem::is_regular_file(path)) throw_input_error(path, "file not found");
    torch::Tensor t = read_npy(path);
    if (t.dim() != 2) throw_input_error(path, 0, "a [H, W] depth array", "rank " + std::to_string(t.dim()));
    if (t.scalar_type() != torch::kFloat32 && t.scalar_type() != torch::kFloat64) {
      throw_input_error(path, 0, "float32 or float64 depth", std::string(c10::toString(t.scalar_type())));
    }
    t = t.to(torch::kFloat32).contiguous();
    depth = cv::Mat(static_cast<int>(t.size(0)), static_cast<int>(t.size(1)), CV_32FC1, t.data_ptr<float>()).clone();
  }
  DenseField field{depth, cv::Mat(depth.size(), CV_8UC1)};
  for (int y = 0; y < depth.rows; ++y) {
    const float* d = depth.ptr<float>(y);
    uint8_t* m = field.valid.ptr<uint8_t>(y);
    for (int x = 0; x < depth.cols; ++x) m[x] = (std::isfinite(d[x]) && d[x] > 0.0f) ? 1 : 0;
  }
  return field;
}

std::optional<DenseField> read_field_if_present(const std::string& path, const cv::Size& image_size,
                                                DenseField (*reader)(const std::string&)) {
  if (!std::filesystem::is_regular_file(path)) return std::nullopt;
  DenseField field = reader(path);
  if (field.values.size() != image_size) {
    throw_input_error(path, 0, "ground truth of the image size " + std::to_string(image_size.width) + "x" +
                                   std::to_string(image_size.height),
                      std::to_string(field.values.cols) + "x" + std::to_string(field.values.rows));
  }
  return field;
}

}  // namespace sfvo::dataset
