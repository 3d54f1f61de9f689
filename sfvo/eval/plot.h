#pragma once

#include <string>

#include "sfvo/eval/evaluation.h"

namespace sfvo::eval {

/// Which two world axes the top view shows.
enum class TopViewPlane {
  kXZ,  ///< KITTI-style camera frames: x right, z forward, y down.
  kXY,  ///< z-up worlds (EuRoC's Vicon frame, TUM).
};

/// Options of the evaluation plot.
struct PlotOptions {
  TopViewPlane plane = TopViewPlane::kXZ;
  int panel_width_px = 900;
  int height_px = 800;
  std::string title;  ///< Shown above the panels (e.g. the estimate's file name).
};

/// Draws the evaluation as a PNG: left, the top view of ground truth against the aligned estimate
/// (equal axis scale, metres); right, the ATE translation error over the trajectory.
/// Throws InputError naming the path when the image cannot be written.
void write_evaluation_plot(const std::string& path, const EvaluationResult& result, const PlotOptions& options = {});

}  // namespace sfvo::eval
