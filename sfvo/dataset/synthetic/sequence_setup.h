#pragma once

#include <memory>

#include "sfvo/dataset/synthetic/renderer.h"
#include "sfvo/dataset/synthetic/scene.h"
#include "sfvo/dataset/synthetic/synth_options.h"
#include "sfvo/dataset/synthetic/texture.h"

namespace sfvo::dataset::synthetic {

/// What every layout's writer takes from SynthOptions the same way: the scene's seed, moving
/// objects and time span, the textures, and how views are rendered.
struct SequenceSetup {
  SceneOptions scene;
  std::shared_ptr<const TextureBank> textures;
  RenderOptions render;
};

/// The setup of a sequence of `duration_s` seconds (the span the moving objects must cover).
SequenceSetup sequence_setup(const SynthOptions& options, double duration_s);

}  // namespace sfvo::dataset::synthetic
