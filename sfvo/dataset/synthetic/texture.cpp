#include "sfvo/dataset/synthetic/texture.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>

namespace sfvo::dataset::synthetic {
namespace {

// Mirrored repeat keeps the texture continuous across tile borders, so flow and stereo matching
// see no artificial seams.
inline int mirror(int i, int n) {
  const int period = 2 * n;
  int m = i % period;
  if (m < 0) m += period;
  return m < n ? m : period - 1 - m;
}

// OpenCV's sample folder mixes photographs with charts, logos, masks and calibration boards, which
// would give large flat or periodic surfaces (stereo and flow ambiguities): skip them by name.
bool looks_like_photo(const std::string& name) {
  static const char* kNotPhotos[] = {"chess", "logo", "gradient", "digits", "mask", "left", "right", "text",
                                     "box", "pic", "sudoku", "templ", "tmpl", "notes", "ml.", "cards",
                                     "ellipses", "blob", "alphabet", "GT", "blox", "data"};
  for (const char* fragment : kNotPhotos) {
    if (name.find(fragment) != std::string::npos) return false;
  }
  return true;
}

}  // namespace

Texture::Texture(const cv::Mat& bgr8, std::string name) : name_(std::move(name)) {
  cv::Mat level;
  bgr8.convertTo(level, CV_32FC3, 1.0 / 255.0);
  levels_.push_back(level);
  while (levels_.back().cols >= 8 && levels_.back().rows >= 8) {
    cv::Mat next;
    cv::pyrDown(levels_.back(), next);
    levels_.push_back(next);
  }
}

cv::Vec3f Texture::sample_level(int level, double u, double v) const {
  const cv::Mat& image = levels_[static_cast<size_t>(level)];
  const double scale = std::ldexp(1.0, -level);
  const double x = u * scale - 0.5;
  const double y = v * scale - 0.5;
  const double fx = std::floor(x);
  const double fy = std::floor(y);
  const float ax = static_cast<float>(x - fx);
  const float ay = static_cast<float>(y - fy);
  // Texel indices stay small: callers pass coordinates of at most a few million texels.
  const int x0 = static_cast<int>(fx);
  const int y0 = static_cast<int>(fy);
  const int xa = mirror(x0, image.cols), xb = mirror(x0 + 1, image.cols);
  const int ya = mirror(y0, image.rows), yb = mirror(y0 + 1, image.rows);
  const cv::Vec3f* ra = image.ptr<cv::Vec3f>(ya);
  const cv::Vec3f* rb = image.ptr<cv::Vec3f>(yb);
  return (ra[xa] * (1.0f - ax) + ra[xb] * ax) * (1.0f - ay) + (rb[xa] * (1.0f - ax) + rb[xb] * ax) * ay;
}

cv::Vec3f Texture::sample(double u, double v, double texels_per_pixel) const {
  const double lod = std::log2(std::max(1.0, texels_per_pixel));
  const int top = static_cast<int>(levels_.size()) - 1;
  if (lod >= top) return sample_level(top, u, v);
  const int l0 = static_cast<int>(lod);
  const float a = static_cast<float>(lod - l0);
  if (a < 1e-3f) return sample_level(l0, u, v);
  return sample_level(l0, u, v) * (1.0f - a) + sample_level(l0 + 1, u, v) * a;
}

cv::Mat procedural_texture(uint64_t seed, int side) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  cv::Mat acc(side, side, CV_32FC3, cv::Scalar(0, 0, 0));
  const cv::Vec3f base(unit(rng), unit(rng), unit(rng));
  // Octaves of smoothed value noise, each with its own colour direction.
  float amplitude = 0.5f;
  for (int cells = 4; cells <= side / 2; cells *= 2) {
    cv::Mat noise(cells, cells, CV_32FC1);
    for (int i = 0; i < cells * cells; ++i) noise.at<float>(i) = unit(rng) - 0.5f;
    cv::Mat up;
    cv::resize(noise, up, cv::Size(side, side), 0, 0, cv::INTER_CUBIC);
    const cv::Vec3f tint(0.5f + unit(rng), 0.5f + unit(rng), 0.5f + unit(rng));
    for (int y = 0; y < side; ++y) {
      const float* n = up.ptr<float>(y);
      cv::Vec3f* a = acc.ptr<cv::Vec3f>(y);
      for (int x = 0; x < side; ++x) a[x] += tint * (amplitude * n[x]);
    }
    amplitude *= 0.7f;
  }
  cv::Mat image(side, side, CV_8UC3);
  for (int y = 0; y < side; ++y) {
    const cv::Vec3f* a = acc.ptr<cv::Vec3f>(y);
    cv::Vec3b* o = image.ptr<cv::Vec3b>(y);
    for (int x = 0; x < side; ++x) {
      for (int c = 0; c < 3; ++c) {
        o[x][c] = cv::saturate_cast<uint8_t>(255.0f * (0.25f + 0.5f * base[c] + a[x][c]));
      }
    }
  }
  // Strokes and blobs give corners and edges that matching can lock onto.
  std::uniform_int_distribution<int> pos(0, side - 1);
  for (int i = 0; i < 60; ++i) {
    const cv::Scalar colour(255 * unit(rng), 255 * unit(rng), 255 * unit(rng));
    if (i % 2 == 0) {
      cv::circle(image, {pos(rng), pos(rng)}, 2 + pos(rng) % (side / 16 + 1), colour, cv::FILLED, cv::LINE_AA);
    } else {
      cv::line(image, {pos(rng), pos(rng)}, {pos(rng), pos(rng)}, colour, 1 + pos(rng) % 3, cv::LINE_AA);
    }
  }
  return image;
}

cv::Mat make_texture_variant(const cv::Mat& bgr8, uint64_t seed) {
  std::mt19937_64 rng(seed * 0x9e3779b97f4a7c15u + 0x5bd1e995u);
  auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  const int w = std::max(std::min(bgr8.cols, 128), static_cast<int>(bgr8.cols * uniform(0.5, 1.0)));
  const int h = std::max(std::min(bgr8.rows, 128), static_cast<int>(bgr8.rows * uniform(0.5, 1.0)));
  const int x = std::uniform_int_distribution<int>(0, bgr8.cols - w)(rng);
  const int y = std::uniform_int_distribution<int>(0, bgr8.rows - h)(rng);
  cv::Mat out = bgr8(cv::Rect(x, y, w, h)).clone();
  const int turns = std::uniform_int_distribution<int>(0, 3)(rng);
  if (turns > 0) {
    const cv::RotateFlags flags[] = {cv::ROTATE_90_CLOCKWISE, cv::ROTATE_180, cv::ROTATE_90_COUNTERCLOCKWISE};
    cv::rotate(out, out, flags[turns - 1]);
  }
  if (uniform(0.0, 1.0) < 0.5) cv::flip(out, out, 1);
  std::vector<cv::Mat> channels;
  cv::split(out, channels);
  std::shuffle(channels.begin(), channels.end(), rng);
  cv::merge(channels, out);
  // Contrast about the mean of all channels, then gamma, through one lookup table.
  const double contrast = uniform(0.6, 1.4), gamma = uniform(0.6, 1.6);
  const cv::Scalar channel_means = cv::mean(out);
  const double mean = (channel_means[0] + channel_means[1] + channel_means[2]) / (3.0 * 255.0);
  cv::Mat table(1, 256, CV_8U);
  for (int i = 0; i < 256; ++i) {
    const double v = std::clamp(mean + contrast * (i / 255.0 - mean), 0.0, 1.0);
    table.at<uchar>(i) = cv::saturate_cast<uchar>(255.0 * std::pow(v, gamma));
  }
  cv::LUT(out, table, out);
  return out;
}

TextureBank::TextureBank(const std::vector<std::string>& folders, uint64_t seed, int max_textures, int max_side,
                         int variants_per_photo) {
  std::vector<std::filesystem::path> files;
  for (const auto& folder : folders) {
    std::error_code ec;
    if (!std::filesystem::is_directory(folder, ec)) continue;
    for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
      std::string ext = entry.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
      if (entry.is_regular_file() && (ext == ".jpg" || ext == ".jpeg" || ext == ".png")) files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) {
    return a.filename() != b.filename() ? a.filename() < b.filename() : a < b;
  });
  std::mt19937_64 rng(seed ^ 0x7e47u);
  std::shuffle(files.begin(), files.end(), rng);
  for (const auto& file : files) {
    if (photo_count_ >= max_textures) break;
    cv::Mat image = cv::imread(file.string(), cv::IMREAD_COLOR);
    // Small, nearly flat or synthetic-looking images (logos, masks, charts) make poor surfaces.
    if (image.empty() || image.cols < 128 || image.rows < 128 || !looks_like_photo(file.filename().string())) continue;
    cv::Scalar mean, stddev;
    cv::meanStdDev(image, mean, stddev);
    if ((stddev[0] + stddev[1] + stddev[2]) / 3.0 < 30.0) continue;
    const double scale = static_cast<double>(max_side) / std::max(image.cols, image.rows);
    if (scale < 1.0) cv::resize(image, image, cv::Size(), scale, scale, cv::INTER_AREA);
    textures_.emplace_back(image, file.filename().string());
    ++photo_count_;
    for (int k = 1; k <= variants_per_photo; ++k) {
      const uint64_t variant_seed = seed * 7919u + static_cast<uint64_t>(photo_count_) * 131u + static_cast<uint64_t>(k);
      textures_.emplace_back(make_texture_variant(image, variant_seed), file.filename().string() + "~" + std::to_string(k));
    }
  }
  for (int i = 0; static_cast<int>(textures_.size()) < std::max(max_textures / 2, 4); ++i) {
    const uint64_t texture_seed = seed * 1000003u + static_cast<uint64_t>(i);
    textures_.emplace_back(procedural_texture(texture_seed, 256), "procedural_" + std::to_string(i));
  }
}

std::vector<std::string> default_texture_folders() {
  if (const char* env = std::getenv("SFVO_TEXTURE_DIRS")) {
    std::vector<std::string> out;
    std::string s(env);
    size_t start = 0;
    while (start <= s.size()) {
      const size_t end = s.find(':', start);
      const std::string part = s.substr(start, end == std::string::npos ? std::string::npos : end - start);
      if (!part.empty()) out.push_back(part);
      if (end == std::string::npos) break;
      start = end + 1;
    }
    return out;
  }
  std::vector<std::string> out;
#ifdef SFVO_SOURCE_DIR
  out.push_back(std::string(SFVO_SOURCE_DIR) + "/../shared/textures");
#endif
  out.push_back("/usr/share/doc/opencv-doc/examples/data");
  return out;
}

}  // namespace sfvo::dataset::synthetic
