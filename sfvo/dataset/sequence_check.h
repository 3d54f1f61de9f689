#pragma once

#include "sfvo/dataset/data_options.h"
#include "sfvo/dataset/stereo_alignment.h"
#include "sfvo/dataset/stereo_sequence.h"
#include "sfvo/geometry/stereo_camera.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace sfvo::dataset {

/// What check_sequence reads.
struct SequenceCheckOptions {
  /// Decode the images of every n-th frame (1: all), to find missing, unreadable or wrongly sized files.
  size_t image_stride = 1;
  /// Frames, evenly spaced over the sequence, whose left and right images are matched to check the
  /// rectification (0: none).
  size_t stereo_probe_frames = 8;

  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// A sequence's health before a long training or inference run: what was read, the figures that tell
/// a calibration or ground-truth mistake, and the problems and warnings found.
struct SequenceReport {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::string name;
  bool opened = true;  ///< false when the loader refused the sequence (its message is the one problem)
  size_t frames = 0;
  cv::Size image_size;
  StereoCamera camera;
  size_t images_read = 0;      ///< frames whose two images decoded
  size_t unreadable_frames = 0;
  double median_frame_interval_s = kNaN;
  double max_frame_interval_s = kNaN;
  size_t ground_truth_frames = 0;
  /// Ground-truth motion between consecutive frames that both have a pose.
  double path_length_m = 0.0;
  double median_step_m = kNaN;
  double max_step_m = kNaN;
  double max_step_deg = kNaN;
  StereoAlignment stereo;
  /// Each makes the sequence unusable as it stands (names the frame or file).
  std::vector<std::string> problems;
  /// Worth a look, but the sequence can be used.
  std::vector<std::string> warnings;

  bool ok() const { return problems.empty(); }
};

/// Reads a sequence the way training and inference will (images, timestamps, ground truth) and checks
/// its calibration on matched features. Bad frames are reported, not thrown.
SequenceReport check_sequence(const StereoSequence& sequence, const SequenceCheckOptions& options = {});

/// The calibration part of check_sequence alone, on `probe_frames` frames spread over the sequence:
/// a quick look (a few frames read) that sfvo_infer and sfvo_train take before they run. Frames that do not read
/// are skipped; too few matches give a warning.
struct CalibrationCheck {
  StereoAlignment stereo;
  bool checked = false;  ///< enough features matched to judge the rectification
  std::vector<std::string> problems;
  std::vector<std::string> warnings;
  /// What a user should hear: the problems, and the warnings when the rectification was judged.
  std::vector<std::string> messages() const;
};
CalibrationCheck check_stereo_calibration(const StereoSequence& sequence, size_t probe_frames = 3);

/// Opens and checks every sequence of the sets (an experiment config's data.train and
/// data.validation). A sequence that does not open gets a report whose one problem is the loader's
/// message (which names the file), so that one run lists every broken sequence.
std::vector<SequenceReport> check_sequence_sets(const std::vector<SequenceSet>& sets,
                                                const SequenceCheckOptions& options = {});

/// A few lines for a terminal, problems and warnings last.
std::string format_sequence_report(const SequenceReport& report);

/// The report as JSON (NaN as null).
nlohmann::json to_json(const SequenceReport& report);

}  // namespace sfvo::dataset
