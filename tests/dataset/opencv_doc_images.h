#pragma once

#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>

#include <string>

namespace sfvo::test {

/// An image of Debian's opencv-doc package (tools/install_deps.sh installs it), e.g. the real
/// Middlebury 2006 "Aloe" stereo pair at full size with its ground-truth disparity ("aloeL.jpg",
/// "aloeR.jpg", "aloeGT.png": pixels at that size, 0 where unknown). Fails the test when absent.
inline cv::Mat opencv_doc_image(const std::string& name, int flags = cv::IMREAD_COLOR) {
  const cv::Mat image = cv::imread("/usr/share/doc/opencv-doc/examples/data/" + name, flags);
  INFO("opencv-doc image " << name);
  REQUIRE_FALSE(image.empty());
  return image;
}

}  // namespace sfvo::test
