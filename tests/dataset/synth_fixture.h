#pragma once

#include "sfvo/dataset/stereo_sequence.h"
#include "sfvo/dataset/synthetic/synth_options.h"

#include <cstddef>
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

/// EuRoC layout, 8 frames at 188x120, seed 5; with `dynamic`, two moving boxes.
const TinySequence& tiny_euroc(bool dynamic = false);

/// A sequence's stored ground-truth flow of frame i against the flow that its ground-truth depth
/// and poses give for a static scene.
struct FlowCheck {
  double max_error = 0.0;  // px, over the pixels that follow the static-scene flow
  long valid = 0;
  long total = 0;
  long moving = 0;  // valid pixels whose flow differs from the static-scene flow by more than 1 px
};

/// Requires (Catch2) frame i's depth and the flow in the given direction.
FlowCheck check_ground_truth_flow(const dataset::StereoSequence& seq, size_t i, bool forward);

/// A sequence's stored disparity of frame i against fx·b / depth of its camera.
struct DisparityCheck {
  double max_error = 0.0;  // px, over the valid pixels
  long valid = 0;
  long total = 0;
};

/// Requires (Catch2) frame i's disparity and depth.
DisparityCheck check_ground_truth_disparity(const dataset::StereoSequence& seq, size_t i);

}  // namespace sfvo::test
