// Seeded variants of the renderer's photographs (TextureBank's variants_per_photo): more surfaces
// from the same files, and with none the bank of every sequence rendered before they existed.
#include <catch2/catch.hpp>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <string>

#include "sfvo/dataset/synthetic/texture.h"
#include "tests/support.h"

using namespace sfvo::dataset::synthetic;

namespace {

// Three noise images that pass the bank's photo checks (at least 128 px, not flat).
std::string photo_folder() {
  const std::string dir = sfvo::test::make_temp_dir("texture_variants");
  for (int i = 0; i < 3; ++i) {
    cv::Mat image(160 + 20 * i, 200, CV_8UC3);
    cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(255));
    cv::imwrite(dir + "/photo" + std::to_string(i) + ".png", image);
  }
  return dir;
}

}  // namespace

TEST_CASE("a texture variant is a seeded crop, turn and intensity change of the photograph", "[dataset][texture]") {
  cv::Mat image(200, 300, CV_8UC3);
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(255));
  const cv::Mat a = make_texture_variant(image, 5), b = make_texture_variant(image, 5), c = make_texture_variant(image, 6);
  REQUIRE(a.type() == CV_8UC3);
  CHECK(cv::norm(a, b, cv::NORM_INF) == 0);  // the same seed, the same variant
  const bool same_size = a.size() == c.size();
  CHECK((!same_size || cv::norm(a, c, cv::NORM_INF) > 0));
  // A crop of 50-100 % of each side, possibly turned by a quarter.
  const int long_side = std::max(a.cols, a.rows), short_side = std::min(a.cols, a.rows);
  CHECK(long_side <= 300);
  CHECK(short_side >= 100);
  CHECK(long_side >= 128);
  // Not the photograph's own pixels: its top-left crop of the variant's size differs.
  if (a.cols <= image.cols && a.rows <= image.rows) {
    CHECK(cv::norm(a, image(cv::Rect(0, 0, a.cols, a.rows)), cv::NORM_L1) > 0);
  }
}

TEST_CASE("a bank with variants holds each photograph and then its variants; without, the bank as before",
          "[dataset][texture]") {
  const std::string folder = photo_folder();
  const TextureBank plain({folder}, 11);
  const TextureBank none({folder}, 11, 12, 512, 0);
  const TextureBank varied({folder}, 11, 12, 512, 2);
  REQUIRE(plain.photo_count() == 3);
  // 0 variants is the default bank: 3 photographs topped up with 3 procedural textures.
  REQUIRE(none.size() == plain.size());
  CHECK(plain.size() == 6);
  for (int i = 0; i < plain.size(); ++i) CHECK(none.at(i).name() == plain.at(i).name());
  // 2 variants: 9 textures from the same 3 photographs, in the same order, no procedural top-up.
  CHECK(varied.photo_count() == 3);
  REQUIRE(varied.size() == 9);
  for (int p = 0; p < 3; ++p) {
    const std::string photo = plain.at(p).name();
    CHECK(varied.at(3 * p).name() == photo);
    CHECK(varied.at(3 * p + 1).name() == photo + "~1");
    CHECK(varied.at(3 * p + 2).name() == photo + "~2");
  }
  // The variants are other pictures: a texel of the photograph and of its variant differ somewhere.
  double differs = 0.0;
  for (int k = 0; k < 50; ++k) {
    const cv::Vec3f a = varied.at(0).sample(3.0 * k + 0.5, 2.0 * k + 0.5, 1.0);
    const cv::Vec3f b = varied.at(1).sample(3.0 * k + 0.5, 2.0 * k + 0.5, 1.0);
    differs += cv::norm(a - b);
  }
  CHECK(differs > 1.0);
}
