#include "sfvo/dataset/synthetic/sequence_setup.h"

namespace sfvo::dataset::synthetic {

SequenceSetup sequence_setup(const SynthOptions& options, double duration_s) {
  SequenceSetup setup;
  setup.scene.seed = options.seed;
  setup.scene.dynamic_objects = options.dynamic_objects;
  setup.scene.start_time_s = 0.0;
  setup.scene.end_time_s = duration_s;
  const auto folders = options.texture_folders.empty() ? default_texture_folders() : options.texture_folders;
  setup.textures = std::make_shared<const TextureBank>(folders, options.seed, /*max_textures=*/12, /*max_side=*/512,
                                                       options.texture_variants);
  setup.render.threads = options.threads;
  setup.render.antialias = options.antialias;
  return setup;
}

}  // namespace sfvo::dataset::synthetic
