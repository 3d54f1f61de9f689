#pragma once

#include "sfvo/dataset/synthetic/synth_options.h"

namespace sfvo::dataset::synthetic {

/// Writes a KITTI odometry sequence: out/sequences/SS/{image_0..image_3, calib.txt, times.txt} and
/// out/poses/SS.txt as the real dataset lays them out, plus ground truth for the colour left camera
/// (cam2): disp_2/ (KITTI-2015 disparity PNG), flow_fw/ and flow_bw/ (KITTI-2015 flow PNG, valid =
/// visible in the other frame) and depth_2/ (float32 .npy, metres).
/// Frames: cam2 and cam3 sit 6 cm left of cam0 and cam1 (with small y/z offsets) as on the KITTI car.
SynthResult write_kitti_sequence(const SynthOptions& options);

}  // namespace sfvo::dataset::synthetic
