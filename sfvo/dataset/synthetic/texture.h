#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace sfvo::dataset::synthetic {

/// An RGB texture with a mip pyramid, sampled with mirrored repeat and trilinear filtering so that
/// distant surfaces neither alias nor shimmer between frames. Values are linear 0..1 (BGR order).
class Texture {
 public:
  /// Builds the pyramid from an 8-bit BGR image (at least 8x8 pixels).
  explicit Texture(const cv::Mat& bgr8, std::string name);

  /// Colour at texel coordinates (u, v) (level-0 texels, any real value) and a footprint of
  /// `texels_per_pixel` level-0 texels per image pixel, which picks the mip level.
  cv::Vec3f sample(double u, double v, double texels_per_pixel) const;

  const std::string& name() const { return name_; }
  int width() const { return levels_.front().cols; }

 private:
  cv::Vec3f sample_level(int level, double u, double v) const;

  std::vector<cv::Mat> levels_;  // CV_32FC3, level 0 first
  std::string name_;
};

/// The textures a scene draws from: photographs found in the given folders (sorted by file name,
/// a seeded choice of at most `max_textures`), topped up with procedural ones so that a machine
/// without any image files still renders rich texture.
///
/// With `variants_per_photo` > 0, each photograph also gives that many seeded variants (named
/// "<file>~<k>"; make_texture_variant), placed after it. A flow network trained on 16 photographs
/// matched only those (docs/results.md, session 33): variants show it more surfaces from the same
/// files. With 0 the bank is exactly what it was before variants existed.
class TextureBank {
 public:
  TextureBank(const std::vector<std::string>& folders, uint64_t seed, int max_textures = 12,
              int max_side = 512, int variants_per_photo = 0);

  int size() const { return static_cast<int>(textures_.size()); }
  const Texture& at(int index) const { return textures_.at(static_cast<size_t>(index)); }
  /// How many photographs the bank loaded. The textures before photo_count() × (1 + variants)
  /// come from them (each photograph, then its variants); the rest are procedural.
  int photo_count() const { return photo_count_; }

 private:
  std::vector<Texture> textures_;
  int photo_count_ = 0;
};

/// A seeded variant of a photograph: a crop of 50-100 % of each side (at least 128 px), a quarter
/// turn and a mirror, a shuffle of the colour channels, and a contrast and gamma change. The same
/// (image, seed) always gives the same variant.
cv::Mat make_texture_variant(const cv::Mat& bgr8, uint64_t seed);

/// A seeded multi-octave noise texture with coloured blobs and strokes (the fallback when no
/// photographs are available). Deterministic for a given seed.
cv::Mat procedural_texture(uint64_t seed, int side);

/// The default texture folders: $SFVO_TEXTURE_DIRS (colon separated) if set, else the shared
/// textures folder beside the checkout and OpenCV's sample images from the opencv-doc package.
std::vector<std::string> default_texture_folders();

}  // namespace sfvo::dataset::synthetic
