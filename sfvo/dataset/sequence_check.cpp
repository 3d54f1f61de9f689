#include "sfvo/dataset/sequence_check.h"

#include "sfvo/core/error.h"
#include "sfvo/core/fixed_format.h"
#include "sfvo/core/median.h"
#include "sfvo/dataset/open_sequence.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace sfvo::dataset {
namespace {

// Limits of what a check calls a problem. A rectified pair matches within a pixel or two of the same
// row; a depth scene median outside 0.2-500 m is more likely a baseline in millimetres or centimetres
// than a scene (indoor rigs see 1-10 m, cars 5-80 m).
constexpr double kMaxRowOffsetPx = 1.0;
constexpr double kSwappedFraction = 0.5;
constexpr double kMinPlausibleDepthM = 0.2;
constexpr double kMaxPlausibleDepthM = 500.0;
constexpr size_t kMinMatches = 20;
// Reported in full up to this many; the rest are counted.
constexpr size_t kMaxListedFrameProblems = 5;

std::string frame_label(size_t i) { return "frame " + std::to_string(i); }

// Frames spread evenly over the sequence, first and last included.
std::vector<size_t> probe_frames(size_t frames, size_t wanted) {
  std::vector<size_t> picked;
  if (frames == 0 || wanted == 0) return picked;
  const size_t count = std::min(frames, wanted);
  for (size_t k = 0; k < count; ++k) {
    const size_t i = count == 1 ? 0 : k * (frames - 1) / (count - 1);
    if (picked.empty() || picked.back() != i) picked.push_back(i);
  }
  return picked;
}

// Every loader refuses timestamps that do not increase when it opens a sequence; gaps it accepts.
void check_timestamps(const StereoSequence& sequence, SequenceReport& report) {
  std::vector<double> intervals_s;
  size_t largest_gap_before = 0;
  double largest_gap_s = 0.0;
  for (size_t i = 1; i < sequence.size(); ++i) {
    intervals_s.push_back(static_cast<double>(sequence.timestamp_ns(i) - sequence.timestamp_ns(i - 1)) * 1e-9);
    if (intervals_s.back() > largest_gap_s) {
      largest_gap_s = intervals_s.back();
      largest_gap_before = i;
    }
  }
  if (intervals_s.empty()) return;
  report.median_frame_interval_s = median(intervals_s);
  report.max_frame_interval_s = largest_gap_s;
  // Dropped frames make larger motions than training saw; say where the largest gap is.
  if (report.max_frame_interval_s > 3.0 * report.median_frame_interval_s) {
    report.warnings.push_back("a gap of " + fixed(report.max_frame_interval_s, 3) + " s before " +
                              frame_label(largest_gap_before) +
                              ", more than 3 times the median frame interval of " +
                              fixed(report.median_frame_interval_s, 3) + " s (dropped frames?)");
  }
}

void check_ground_truth(const StereoSequence& sequence, SequenceReport& report) {
  std::vector<double> steps_m;
  double max_step_rad = 0.0;
  bool have_previous = false;
  Eigen::Isometry3d T_w_previous = Eigen::Isometry3d::Identity();
  for (size_t i = 0; i < sequence.size(); ++i) {
    if (!sequence.has_ground_truth(i)) {
      have_previous = false;
      continue;
    }
    const Eigen::Isometry3d T_w_c = sequence.T_w_c(i);
    if (!T_w_c.matrix().allFinite()) {
      report.problems.push_back(frame_label(i) + ": the ground-truth pose is not finite");
      have_previous = false;
      continue;
    }
    ++report.ground_truth_frames;
    if (have_previous) {
      const Eigen::Isometry3d T_next_cur = T_w_c.inverse() * T_w_previous;
      steps_m.push_back(T_next_cur.translation().norm());
      max_step_rad = std::max(max_step_rad, Eigen::AngleAxisd(T_next_cur.linear()).angle());
    }
    T_w_previous = T_w_c;
    have_previous = true;
  }
  if (report.ground_truth_frames == 0) {
    report.warnings.push_back("no ground-truth poses: usable for inference and for self-supervised training, "
                              "not for pose supervision, validation or evaluation");
    return;
  }
  if (report.ground_truth_frames < sequence.size()) {
    report.warnings.push_back("ground truth covers " + std::to_string(report.ground_truth_frames) + " of " +
                              std::to_string(sequence.size()) + " frames; the others are skipped by training and evaluation");
  }
  if (steps_m.empty()) return;
  for (double step : steps_m) report.path_length_m += step;
  report.median_step_m = median(steps_m);
  report.max_step_m = *std::max_element(steps_m.begin(), steps_m.end());
  report.max_step_deg = max_step_rad * 180.0 / M_PI;
}

// The problems and warnings that the matches of the probed pairs imply.
void judge_alignment(const StereoAlignment& stereo, const StereoCamera& camera, std::vector<std::string>& problems,
                     std::vector<std::string>& warnings) {
  const std::string from = " (from " + std::to_string(stereo.matches) + " features matched in " +
                           std::to_string(stereo.pairs) + " stereo pairs)";
  if (stereo.matches < kMinMatches) {
    warnings.push_back("the rectification could not be checked: only " + std::to_string(stereo.matches) +
                       " features matched in " + std::to_string(stereo.pairs) + " stereo pairs");
    return;
  }
  if (stereo.negative_disparity_fraction > kSwappedFraction) {
    problems.push_back("left and right look swapped: " + fixed(100.0 * stereo.negative_disparity_fraction, 0) +
                       "% of the matched features lie further right in the left image than in the right" + from);
  }
  if (stereo.median_abs_row_offset_px > kMaxRowOffsetPx) {
    problems.push_back("the pairs are not rectified: matched features are " +
                       fixed(stereo.median_abs_row_offset_px, 2) + " px apart in rows (median; expected under " +
                       fixed(kMaxRowOffsetPx, 1) + " px)" + from +
                       "; check the intrinsics, distortion and T_left_right, or that the images are rectified");
  }
  if (std::isfinite(stereo.median_depth_m) &&
      (stereo.median_depth_m < kMinPlausibleDepthM || stereo.median_depth_m > kMaxPlausibleDepthM)) {
    warnings.push_back("matched features lie at a median depth of " + fixed(stereo.median_depth_m, 2) + " m (fx " +
                       fixed(camera.fx, 1) + " px, baseline " + fixed(camera.baseline_m, 4) + " m, median disparity " +
                       fixed(stereo.median_disparity_px, 1) + " px): is the baseline in metres?");
  }
}

// The matches of the probed stereo pairs, gathered frame by frame, and what they say in the end.
struct StereoProbes {
  std::vector<StereoMatch> matches;
  size_t pairs = 0;

  // Matches frame i's pair, or names the frame in `problems` when its two images are identical.
  void add(const StereoFrame& frame, size_t i, std::vector<std::string>& problems) {
    if (cv::norm(frame.left, frame.right, cv::NORM_INF) == 0.0) {
      problems.push_back(frame_label(i) + ": the left and right images are identical (one folder named twice?)");
      return;
    }
    const std::vector<StereoMatch> found = match_stereo_features(frame.left, frame.right);
    matches.insert(matches.end(), found.begin(), found.end());
    ++pairs;
  }

  // The summary, judged into problems and warnings; nothing when no pair was matched.
  StereoAlignment finish(const StereoCamera& camera, std::vector<std::string>& problems,
                         std::vector<std::string>& warnings) const {
    if (pairs == 0) return {};
    const StereoAlignment alignment = summarise_stereo_matches(matches, pairs, camera);
    judge_alignment(alignment, camera, problems, warnings);
    return alignment;
  }
};

void check_images(const StereoSequence& sequence, const SequenceCheckOptions& options, SequenceReport& report) {
  const std::vector<size_t> probes = probe_frames(sequence.size(), options.stereo_probe_frames);
  StereoProbes stereo;
  size_t listed = 0;
  auto is_probe = [&](size_t i) { return std::binary_search(probes.begin(), probes.end(), i); };
  for (size_t i = 0; i < sequence.size(); ++i) {
    if (i % options.image_stride != 0 && !is_probe(i)) continue;
    StereoFrame frame;
    try {
      frame = sequence.frame(i);
    } catch (const std::exception& error) {
      ++report.unreadable_frames;
      if (listed++ < kMaxListedFrameProblems) report.problems.push_back(frame_label(i) + ": " + error.what());
      continue;
    }
    ++report.images_read;
    if (is_probe(i)) stereo.add(frame, i, report.problems);
  }
  if (report.unreadable_frames > kMaxListedFrameProblems) {
    report.problems.push_back(std::to_string(report.unreadable_frames) + " frames in all could not be read");
  }
  report.stereo = stereo.finish(report.camera, report.problems, report.warnings);
}

nlohmann::json number_or_null(double value) { return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(); }

}  // namespace

void SequenceCheckOptions::validate() const {
  if (image_stride < 1) throw std::invalid_argument("image_stride = 0 violates >= 1");
}

SequenceReport check_sequence(const StereoSequence& sequence, const SequenceCheckOptions& options) {
  options.validate();
  SequenceReport report;
  report.name = sequence.name();
  report.frames = sequence.size();
  report.image_size = sequence.image_size();
  report.camera = sequence.camera();
  try {
    report.camera.validate();
  } catch (const std::invalid_argument& error) {
    report.problems.push_back(std::string("rectified camera: ") + error.what());
  }
  if (report.frames < 2) {
    report.problems.push_back("expected at least 2 frames (one frame pair), got " + std::to_string(report.frames));
  }
  check_timestamps(sequence, report);
  check_ground_truth(sequence, report);
  check_images(sequence, options, report);
  return report;
}

std::vector<std::string> CalibrationCheck::messages() const {
  std::vector<std::string> lines = problems;
  if (checked) lines.insert(lines.end(), warnings.begin(), warnings.end());
  return lines;
}

CalibrationCheck check_stereo_calibration(const StereoSequence& sequence, size_t probe_frames_wanted) {
  CalibrationCheck check;
  StereoProbes stereo;
  for (const size_t i : probe_frames(sequence.size(), probe_frames_wanted)) {
    StereoFrame frame;
    try {
      frame = sequence.frame(i);
    } catch (const std::exception&) {
      continue;  // the run that follows reports it, with what it has done
    }
    stereo.add(frame, i, check.problems);
  }
  check.stereo = stereo.finish(sequence.camera(), check.problems, check.warnings);
  check.checked = check.stereo.matches >= kMinMatches;
  return check;
}

std::vector<SequenceReport> check_sequence_sets(const std::vector<SequenceSet>& sets,
                                                const SequenceCheckOptions& options) {
  options.validate();
  std::vector<SequenceReport> reports;
  for (const SequenceSet& set : sets) {
    for (const std::string& sequence : set.sequences) {
      std::unique_ptr<StereoSequence> opened;
      try {
        opened = open_sequence(set.dataset, set.root, sequence, set.rig);
      } catch (const InputError& error) {
        SequenceReport unopened;
        unopened.name = set.dataset + "/" + sequence;
        unopened.opened = false;
        unopened.problems.push_back(std::string("does not open: ") + error.what());
        reports.push_back(std::move(unopened));
        continue;
      }
      reports.push_back(check_sequence(*opened, options));
    }
  }
  return reports;
}

std::string format_sequence_report(const SequenceReport& report) {
  std::ostringstream text;
  if (!report.opened) {
    text << report.name << ": NOT USABLE\n";
    for (const std::string& problem : report.problems) text << "  problem: " << problem << "\n";
    return text.str();
  }
  const StereoCamera& camera = report.camera;
  text << report.name << ": " << report.frames << " frames of " << report.image_size.width << "x"
       << report.image_size.height << ", " << report.images_read << " read";
  if (report.unreadable_frames > 0) text << ", " << report.unreadable_frames << " unreadable";
  text << "\n  rectified camera: fx " << fixed(camera.fx, 2) << ", fy " << fixed(camera.fy, 2) << ", cx "
       << fixed(camera.cx, 2) << ", cy " << fixed(camera.cy, 2) << " px, baseline " << fixed(camera.baseline_m, 4)
       << " m\n";
  if (std::isfinite(report.median_frame_interval_s)) {
    text << "  frame interval: median " << fixed(report.median_frame_interval_s, 4) << " s, max "
         << fixed(report.max_frame_interval_s, 4) << " s\n";
  }
  text << "  ground truth: " << report.ground_truth_frames << " frames";
  if (std::isfinite(report.median_step_m)) {
    text << ", path " << fixed(report.path_length_m, 2) << " m, step median " << fixed(report.median_step_m, 3)
         << " m, max " << fixed(report.max_step_m, 3) << " m and " << fixed(report.max_step_deg, 2) << " deg";
  }
  text << "\n";
  const StereoAlignment& stereo = report.stereo;
  if (stereo.pairs > 0) {
    text << "  stereo: " << stereo.matches << " features matched in " << stereo.pairs << " pairs";
    if (stereo.matches > 0) {
      text << ", row offset median " << fixed(stereo.median_abs_row_offset_px, 2) << " px, disparity median "
           << fixed(stereo.median_disparity_px, 1) << " px (depth " << fixed(stereo.median_depth_m, 2) << " m)";
      if (std::isfinite(stereo.negative_disparity_fraction)) {
        text << ", negative disparities " << fixed(100.0 * stereo.negative_disparity_fraction, 1) << "%";
      }
    }
    text << "\n";
  }
  for (const std::string& problem : report.problems) text << "  problem: " << problem << "\n";
  for (const std::string& warning : report.warnings) text << "  warning: " << warning << "\n";
  text << "  " << (report.ok() ? "ok" : "NOT USABLE as it stands") << "\n";
  return text.str();
}

nlohmann::json to_json(const SequenceReport& report) {
  const StereoCamera& camera = report.camera;
  const StereoAlignment& stereo = report.stereo;
  return {
      {"name", report.name},
      {"ok", report.ok()},
      {"opened", report.opened},
      {"frames", report.frames},
      {"width", report.image_size.width},
      {"height", report.image_size.height},
      {"images_read", report.images_read},
      {"unreadable_frames", report.unreadable_frames},
      {"camera", {{"fx", camera.fx}, {"fy", camera.fy}, {"cx", camera.cx}, {"cy", camera.cy}, {"baseline_m", camera.baseline_m}}},
      {"median_frame_interval_s", number_or_null(report.median_frame_interval_s)},
      {"max_frame_interval_s", number_or_null(report.max_frame_interval_s)},
      {"ground_truth_frames", report.ground_truth_frames},
      {"path_length_m", report.path_length_m},
      {"median_step_m", number_or_null(report.median_step_m)},
      {"max_step_m", number_or_null(report.max_step_m)},
      {"max_step_deg", number_or_null(report.max_step_deg)},
      {"stereo",
       {{"pairs", stereo.pairs},
        {"matches", stereo.matches},
        {"median_abs_row_offset_px", number_or_null(stereo.median_abs_row_offset_px)},
        {"negative_disparity_fraction", number_or_null(stereo.negative_disparity_fraction)},
        {"median_disparity_px", number_or_null(stereo.median_disparity_px)},
        {"median_depth_m", number_or_null(stereo.median_depth_m)}}},
      {"problems", report.problems},
      {"warnings", report.warnings},
  };
}

}  // namespace sfvo::dataset
