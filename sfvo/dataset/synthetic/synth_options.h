#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace sfvo::dataset::synthetic {

/// What `sfvo_synth` generates.
struct SynthOptions {
  std::string layout = "kitti";  // "kitti" or "euroc"
  std::string out_dir;
  int frames = 100;
  uint64_t seed = 0;
  /// Image size; 0 picks the layout's default (KITTI 640x192, EuRoC 752x480).
  int width = 0;
  int height = 0;
  int dynamic_objects = 0;
  /// Sequence name; empty picks "00" (KITTI) or "SYNTH_01" (EuRoC).
  std::string sequence;
  /// Texture folders; empty uses default_texture_folders().
  std::vector<std::string> texture_folders;
  /// Seeded variants of each photograph in the texture bank (TextureBank); 0: none.
  int texture_variants = 0;
  int threads = 0;
  bool antialias = true;
  /// KITTI: also render the gray cameras image_0/image_1 (the poses refer to cam0).
  bool gray = true;

  /// Throws std::invalid_argument naming every field that violates its rule.
  void validate() const;
  /// The options with the layout's defaults filled in.
  SynthOptions resolved() const;
};

/// What was generated, for tests and the log line.
struct SynthResult {
  std::string sequence_dir;
  /// Per frame: the camera trajectory the generator used, in the world frame its files use.
  /// KITTI: T_w_c0 (the gray left camera, world = cam0 at frame 0). EuRoC: T_w_c0 of the
  /// unrectified cam0 in the ground-truth world (z up).
  std::vector<Eigen::Isometry3d> T_w_c0;
  std::vector<double> times_s;
  int photo_textures = 0;
  double seconds = 0.0;
};

/// Generates one sequence in the options' layout.
SynthResult generate_sequence(const SynthOptions& options);

}  // namespace sfvo::dataset::synthetic
