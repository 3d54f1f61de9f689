#pragma once

#include <opencv2/core.hpp>

#include <optional>
#include <string>

namespace sfvo::dataset {

/// A dense per-pixel field with a validity mask, as decoded from a ground-truth file.
/// Shapes: `values` is CV_32FC1 (disparity, depth) or CV_32FC2 (flow u, v), `valid` CV_8UC1 (0/1).
struct DenseField {
  cv::Mat values;
  cv::Mat valid;
};

/// Writes a disparity map in the KITTI-2015 encoding: uint16 PNG = round(disparity·256), 0 invalid.
/// Values must be in [0, 255.99]; pixels with valid = 0, non-finite or <= 0 disparity store 0.
/// Shapes: disparity CV_32FC1, valid CV_8UC1 of the same size. Throws InputError naming the path.
void write_disparity_png(const std::string& path, const cv::Mat& disparity, const cv::Mat& valid);

/// Reads a KITTI-2015 disparity PNG (16-bit, one channel). Throws InputError naming the file when it
/// is missing, not 16-bit, or has more than one channel.
DenseField read_disparity_png(const std::string& path);

/// Writes optical flow in the KITTI-2015 encoding: a 16-bit 3-channel PNG whose channels as stored
/// (R, G, B) are u·64 + 2^15, v·64 + 2^15, valid. Flow beyond ±511.98 px is marked invalid.
/// Shapes: flow CV_32FC2 (u right, v down, pixels), valid CV_8UC1.
void write_flow_png(const std::string& path, const cv::Mat& flow, const cv::Mat& valid);

/// Reads a KITTI-2015 flow PNG; invalid pixels get flow 0. Throws InputError naming the file.
DenseField read_flow_png(const std::string& path);

/// Writes metric depth as a float32 .npy [H, W]; 0 marks pixels without a surface.
void write_depth_npy(const std::string& path, const cv::Mat& depth);

/// Reads depth from a float32/float64 .npy [H, W] or a PFM (one channel); valid = finite and > 0.
/// Throws InputError naming the file for any other shape or dtype.
DenseField read_depth(const std::string& path);

/// A sequence's ground-truth file for one frame, read with `reader` (one of the above) when it
/// exists: nullopt when there is none (datasets lack some fields for some frames), InputError
/// naming the file when it is not of the sequence's image size.
std::optional<DenseField> read_field_if_present(const std::string& path, const cv::Size& image_size,
                                                DenseField (*reader)(const std::string&));

}  // namespace sfvo::dataset
