#pragma once

#include "sfvo/dataset/synthetic/synth_options.h"

#include <string>

namespace sfvo::test {

/// A tiny synthetic sequence rendered once per test process (through the library, not the binary).
struct TinySequence {
  std::string root;  // dataset root (KITTI: root/sequences/00; EuRoC: root/SYNTH_01/mav0)
  dataset::synthetic::SynthOptions options;
  dataset::synthetic::SynthResult result;
};

/// KITTI layout, 6 frames at 160x96, seed 7; with `dynamic`, two moving cars.
const TinySequence& tiny_kitti(bool dynamic = false);

/// EuRoC layout, 8 frames at 188x120, seed 5.
const TinySequence& tiny_euroc();

}  // namespace sfvo::test
