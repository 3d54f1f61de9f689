#pragma once

#include "sfvo/dataset/synthetic/synth_options.h"

namespace sfvo::dataset::synthetic {

/// Writes an EuRoC MAV (ASL) sequence: out/SS/mav0/{cam0,cam1}/{data.csv, data/*.png, sensor.yaml}
/// with distorted, unrectified gray images rendered exactly (each distorted pixel's ray is
/// undistorted and cast), and out/SS/mav0/state_groundtruth_estimate0/data.csv: the body pose at
/// 200 Hz (17 columns, quaternion w first) in a z-up world, with a non-identity T_BS per camera.
/// Beyond the real layout, out/SS/mav0/dense_ground_truth holds the exact disparity, depth and
/// forward/backward flow of the rectified left image (as EurocSequence rectifies it) per frame.
SynthResult write_euroc_sequence(const SynthOptions& options);

}  // namespace sfvo::dataset::synthetic
