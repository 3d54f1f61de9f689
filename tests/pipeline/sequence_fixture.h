#pragma once

#include <string>

#include "sfvo/dataset/synthetic/synth_options.h"

namespace sfvo::test {

/// A synthetic KITTI-layout sequence "00" (colour cameras only, so the plain "kitti" kind reads the
/// cameras that carry the dense ground truth), rendered once per test process and key.
struct SyntheticKitti {
  std::string root;
  dataset::synthetic::SynthResult result;
};

const SyntheticKitti& synthetic_kitti(int frames, int width, int height, uint64_t seed);

}  // namespace sfvo::test
