#pragma once

#include <opencv2/core.hpp>
#include <torch/torch.h>

#include <string>

namespace sfvo::dataset {

/// How an image file is decoded.
enum class ColorMode { kGray, kColor };

/// Reads an 8-bit image as CV_8UC1 (kGray) or CV_8UC3 BGR (kColor); 16-bit files are scaled to 8 bit.
/// Throws InputError naming the file when it is missing or cannot be decoded.
cv::Mat read_image(const std::string& path, ColorMode mode);

/// Writes an image (PNG/JPEG by extension) through a temporary file and a rename.
/// Throws InputError naming the path when it cannot be written.
void write_image(const std::string& path, const cv::Mat& image);

/// Converts an 8-bit gray or BGR image to a float tensor [3, H, W] in RGB order with values 0..255
/// (gray is replicated into the three channels, which is what the UniMatch backbone expects).
torch::Tensor image_to_tensor(const cv::Mat& image);

}  // namespace sfvo::dataset
