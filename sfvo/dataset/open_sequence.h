#pragma once

#include "sfvo/dataset/stereo_sequence.h"

#include <memory>
#include <string>

namespace sfvo::dataset {

/// Opens a sequence by dataset kind, as `sfvo_infer --dataset KIND --root DIR --sequence SS [--rig rig.json]`:
///  - "kitti": DIR/sequences/SS (+ DIR/poses/SS.txt); the gray pair when image_0 exists, else colour;
///    "kitti-gray" / "kitti-color" choose explicitly;
///  - "euroc": DIR/SS/mav0;
///  - "rig": the JSON rig file `rig_path`, paths relative to DIR (or to the rig file when DIR is empty).
/// Throws InputError for an unknown kind or a missing argument, and whatever the loader throws.
std::unique_ptr<StereoSequence> open_sequence(const std::string& kind, const std::string& root,
                                              const std::string& sequence, const std::string& rig_path = "");

}  // namespace sfvo::dataset
