#include "sfvo/dataset/image_io.h"

#include "sfvo/core/error.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>

namespace sfvo::dataset {

cv::Mat read_image(const std::string& path, ColorMode mode) {
  if (!std::filesystem::is_regular_file(path)) throw_input_error(path, "image file not found");
  cv::Mat image;
  try {
    image = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw_input_error(path, 0, "a decodable image", e.what());
  }
  if (image.empty()) throw_input_error(path, 0, "a decodable image", "a file OpenCV cannot read");
  if (image.depth() == CV_16U) image.convertTo(image, CV_8U, 1.0 / 256.0);
  if (image.depth() != CV_8U) throw_input_error(path, 0, "an 8- or 16-bit image", "depth " + std::to_string(image.depth()));
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
  if (mode == ColorMode::kGray && image.channels() == 3) cv::cvtColor(image, image, cv::COLOR_BGR2GRAY);
  if (mode == ColorMode::kColor && image.channels() == 1) cv::cvtColor(image, image, cv::COLOR_GRAY2BGR);
  return image;
}

void write_image(const std::string& path, const cv::Mat& image) {
  const std::filesystem::path target(path);
  const std::string tmp = (target.parent_path() / ("." + target.filename().string() + ".tmp")).string() +
                          target.extension().string();
  bool ok = false;
  try {
    ok = cv::imwrite(tmp, image);
  } catch (const cv::Exception& e) {
    throw_input_error(path, std::string("cannot write image: ") + e.what());
  }
  if (!ok) throw_input_error(path, "cannot write image");
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw_input_error(path, "cannot rename " + tmp + ": " + ec.message());
}

torch::Tensor image_to_tensor(const cv::Mat& image) {
  TORCH_CHECK(image.depth() == CV_8U && (image.channels() == 1 || image.channels() == 3),
              "image_to_tensor: expected an 8-bit gray or BGR image, got type ", image.type());
  cv::Mat rgb;
  if (image.channels() == 1) {
    cv::cvtColor(image, rgb, cv::COLOR_GRAY2RGB);
  } else {
    cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB);
  }
  torch::Tensor hwc = torch::from_blob(rgb.data, {rgb.rows, rgb.cols, 3}, torch::kUInt8);  // [H, W, 3]
  return hwc.permute({2, 0, 1}).to(torch::kFloat32).contiguous();                          // [3, H, W]
}

}  // namespace sfvo::dataset
