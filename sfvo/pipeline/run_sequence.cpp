#include "sfvo/pipeline/run_sequence.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <map>
#include <sstream>
#include <vector>

#include "sfvo/core/atomic_file.h"
#include "sfvo/core/error.h"
#include "sfvo/core/timer.h"
#include "sfvo/dataset/prefetching_sequence.h"
#include "sfvo/eval/trajectory_io.h"

namespace sfvo::pipeline {
namespace {

namespace fs = std::filesystem;

void write_trajectory(const std::string& path, eval::TrajectoryFormat format, const eval::Trajectory& trajectory) {
  if (format == eval::TrajectoryFormat::kTum) {
    eval::write_tum_trajectory(path, trajectory);
  } else {
    eval::write_kitti_trajectory(path, trajectory);
  }
}

void write_overlay(const std::string& dir, size_t index, const FramePair& pair) {
  if (pair.confidence.empty() || pair.image.empty()) return;
  cv::Mat heat_u8, heat, base;
  pair.confidence.convertTo(heat_u8, CV_8U, 255.0);
  cv::applyColorMap(heat_u8, heat, cv::COLORMAP_JET);
  if (pair.image.channels() == 1) {
    cv::cvtColor(pair.image, base, cv::COLOR_GRAY2BGR);
  } else {
    base = pair.image;
  }
  cv::Mat overlay;
  cv::addWeighted(base, 0.5, heat, 0.5, 0.0, overlay);
  std::ostringstream name;
  name << std::setw(6) << std::setfill('0') << index << ".png";
  const std::string path = (fs::path(dir) / name.str()).string();
  if (!cv::imwrite(path, overlay)) throw_input_error(path, "cannot write the confidence overlay");
}

class Progress {
 public:
  Progress(bool enabled, size_t total) : enabled_(enabled), total_(total), tty_(isatty(fileno(stderr)) != 0) {}
  void update(size_t done, double seconds) {
    if (!enabled_ || total_ == 0) return;
    const int percent = static_cast<int>(100 * done / total_);
    if (!tty_ && percent / 10 == last_decile_ && done != total_) return;
    last_decile_ = percent / 10;
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(kWidth * done / total_);
    std::fprintf(stderr, "%s[%s%s] %zu/%zu  %.1f frames/s%s", tty_ ? "\r" : "", std::string(filled, '#').c_str(),
                 std::string(kWidth - filled, '.').c_str(), done, total_, seconds > 0 ? done / seconds : 0.0,
                 tty_ && done != total_ ? "" : "\n");
    std::fflush(stderr);
  }

 private:
  bool enabled_;
  size_t total_;
  bool tty_;
  int last_decile_ = -1;
};

// An output written over one of the dataset's own files (--out poses/00.txt, say) would destroy the
// ground truth the run is to be compared with, and two outputs naming one file would leave only one
// of them: both are refused before anything is written.
void check_output_paths(const dataset::StereoSequence& sequence, const RunOptions& options) {
  const std::pair<const char*, const std::string*> outputs[] = {
      {"--out", &options.trajectory_path},   {"--save-ground-truth", &options.ground_truth_path},
      {"--timing", &options.timing_path},    {"--covariance", &options.covariance_path},
      {"--health", &options.health_path},    {"--save-confidence", &options.confidence_dir}};
  const auto sources = sequence.source_paths();
  std::vector<std::pair<const char*, fs::path>> seen;
  for (const auto& [flag, path] : outputs) {
    if (path->empty()) continue;
    std::error_code error;
    for (const auto& source : sources) {
      if (fs::equivalent(*path, source, error)) {
        throw_input_error(*path, std::string(flag) + ": expected a path that is not one of " + sequence.name() +
                                     "'s own, got " + source + ", which the run would overwrite");
      }
    }
    const fs::path resolved = fs::weakly_canonical(*path, error);
    if (error) continue;  // an unreadable folder: the write itself reports it
    for (const auto& [other_flag, other] : seen) {
      if (other == resolved) {
        throw_input_error(*path, std::string(flag) + ": expected another path than " + other_flag + "'s, got the same");
      }
    }
    seen.emplace_back(flag, resolved);
  }
}

}  // namespace

RunSummary run_sequence(const dataset::StereoSequence& sequence, Odometry& odometry, const RunOptions& options) {
  if (options.trajectory_path.empty()) throw InputError("run_sequence: expected a trajectory path, got none");
  if (options.format != eval::TrajectoryFormat::kKitti && options.format != eval::TrajectoryFormat::kTum) {
    throw InputError("--format: expected kitti or tum, got " + eval::to_string(options.format));
  }
  check_output_paths(sequence, options);
  const size_t frames = options.max_frames > 0 ? std::min(options.max_frames, sequence.size()) : sequence.size();
  if (frames < 2) {
    throw InputError(sequence.name() + ": expected at least 2 frames to run, got " + std::to_string(frames));
  }
  if (!options.confidence_dir.empty()) {
    std::error_code error;
    fs::create_directories(options.confidence_dir, error);
    if (error) throw_input_error(options.confidence_dir, "cannot create the folder: " + error.message());
  }

  if (!options.ground_truth_path.empty()) {
    size_t missing = 0, first_missing = 0;
    for (size_t i = 0; i < frames; ++i) {
      if (sequence.has_ground_truth(i)) continue;
      if (missing++ == 0) first_missing = i;
    }
    if (missing == frames) {
      throw_input_error(options.ground_truth_path, "expected ground truth to save, got none in " + sequence.name());
    }
    // KITTI files have no timestamps: an evaluator pairs their poses by line, so a frame without
    // ground truth (EuRoC's motion capture starts after its cameras) would shift every later pair.
    if (missing > 0 && options.format == eval::TrajectoryFormat::kKitti) {
      throw_input_error(options.ground_truth_path,
                        "expected ground truth for every frame of " + sequence.name() +
                            " to write it in KITTI format (poses paired by line), got none for " +
                            std::to_string(missing) + " of " + std::to_string(frames) + " frames (first: " +
                            std::to_string(first_missing) + "); use --format tum, whose timestamps pair them");
    }
  }
  const bool has_gt = sequence.has_ground_truth(0);
  odometry.reset(0, has_gt ? sequence.T_w_c(0) : Eigen::Isometry3d::Identity());
  eval::Trajectory estimate, ground_truth;
  std::vector<FrameResult> results;
  std::vector<std::string> stage_names;
  auto add_pose = [&](size_t i, const Eigen::Isometry3d& T_w_c) {
    estimate.T_w_c.push_back(T_w_c);
    estimate.timestamps_s.push_back(static_cast<double>(sequence.timestamp_ns(i)) * 1e-9);
  };
  add_pose(0, odometry.pose());

  auto flush = [&] {
    write_trajectory(options.trajectory_path, options.format, estimate);
    if (!options.ground_truth_path.empty()) {
      ground_truth = {};
      for (size_t i = 0; i < estimate.size(); ++i) {
        if (!sequence.has_ground_truth(i)) continue;
        ground_truth.T_w_c.push_back(sequence.T_w_c(i));
        ground_truth.timestamps_s.push_back(estimate.timestamps_s[i]);
      }
      if (ground_truth.size() > 0) write_trajectory(options.ground_truth_path, options.format, ground_truth);
    }
    if (!options.timing_path.empty()) {
      write_file_atomically(options.timing_path, [&](std::ostream& out) {
        out << "frame";
        for (const auto& name : stage_names) out << "," << name << "_s";
        out << ",total_s\n";
        for (const auto& r : results) {
          std::map<std::string, double> by_stage;
          double total = 0.0;
          for (const auto& [name, s] : r.timings) {
            by_stage[name] += s;
            total += s;
          }
          out << r.index;
          for (const auto& name : stage_names) out << "," << by_stage[name];
          out << "," << total << "\n";
        }
      });
    }
    if (!options.covariance_path.empty()) {
      write_file_atomically(options.covariance_path, [&](std::ostream& out) {
        out << "# frame valid, then the upper triangle of the 6x6 covariance of T_next_cur row by row, order "
               "(rx ry rz tx ty tz), rad and m, left perturbation\n"
            << std::setprecision(9);
        for (const auto& r : results) {
          out << r.index << " " << (r.covariance_valid ? 1 : 0);
          for (int a = 0; a < 6; ++a)
            for (int b = a; b < 6; ++b) out << " " << r.covariance(a, b);
          out << "\n";
        }
      });
    }
    if (!options.health_path.empty()) {
      write_file_atomically(options.health_path, [&](std::ostream& out) {
        out << "frame,solver_valid,healthy,correspondences,weight_mass,residual_px,warm_start_replaced,"
               "flow_consistent_fw,flow_consistent_bw\n";
        for (const auto& r : results) {
          out << r.index << "," << r.solver_valid << "," << r.healthy << "," << r.correspondences << ","
              << r.weight_mass << "," << r.residual_px << "," << r.warm_start_replaced << ","
              << r.flow_consistent_forward << "," << r.flow_consistent_backward << "\n";
        }
      });
    }
  };

  RunSummary summary;
  Progress progress(options.progress, frames - 1);
  const dataset::PrefetchingSequence read_ahead(sequence);
  Stopwatch clock;
  try {
    for (size_t i = 1; i < frames; ++i) {
      if (options.stop != nullptr && options.stop->load()) {
        summary.interrupted = true;
        break;
      }
      FrameResult r = odometry.step(read_ahead);
      for (const auto& stage : r.timings) {
        if (std::find(stage_names.begin(), stage_names.end(), stage.first) == stage_names.end()) {
          stage_names.push_back(stage.first);
        }
      }
      if (!options.confidence_dir.empty()) write_overlay(options.confidence_dir, i - 1, odometry.last_pair());
      add_pose(i, r.T_w_c);
      results.push_back(std::move(r));
      if (i == 1 && options.after_first_pair) options.after_first_pair();
      if (options.flush_every > 0 && results.size() % options.flush_every == 0) flush();
      progress.update(i, clock.elapsed_s());
    }
  } catch (const InputError& e) {
    // The poses so far are kept; say where, since the run stops with this line.
    flush();
    throw InputError(std::string(e.what()) + " (the " + std::to_string(estimate.size()) + " poses before it are in " +
                     options.trajectory_path + ")");
  } catch (...) {
    flush();
    throw;
  }
  flush();

  summary.seconds = clock.elapsed_s();
  summary.frames = estimate.size();
  std::map<std::string, double> stage_sum;
  for (const auto& r : results) {
    if (std::isfinite(r.weight_mass)) {
      summary.mean_weight_mass += r.weight_mass;
    } else {
      ++summary.nonfinite_weight_frames;
    }
    if (r.warm_start_replaced) ++summary.warm_starts_replaced;
    if (r.healthy) {
      ++summary.healthy_frames;
      summary.mean_residual_px += r.residual_px;
    }
    for (const auto& [name, s] : r.timings) stage_sum[name] += s;
  }
  const size_t finite_weight_frames = results.size() - summary.nonfinite_weight_frames;
  if (finite_weight_frames > 0) summary.mean_weight_mass /= finite_weight_frames;
  if (summary.healthy_frames > 0) summary.mean_residual_px /= summary.healthy_frames;
  for (const auto& name : stage_names) {
    summary.mean_stage_s.emplace_back(name, results.empty() ? 0.0 : stage_sum[name] / results.size());
  }
  return summary;
}

std::string to_string(const RunSummary& s) {
  std::ostringstream out;
  const size_t pairs = s.frames > 0 ? s.frames - 1 : 0;
  out << std::fixed << std::setprecision(3) << s.frames << " poses, " << s.healthy_frames << "/" << pairs
      << " frame pairs healthy, mean weight mass ";
  if (s.nonfinite_weight_frames < pairs || pairs == 0) {
    out << s.mean_weight_mass;
  } else {
    out << "n/a";
  }
  if (s.nonfinite_weight_frames > 0) out << " (" << s.nonfinite_weight_frames << " pairs with non-finite weights)";
  if (s.warm_starts_replaced > 0) out << ", " << s.warm_starts_replaced << " warm starts replaced";
  out << ", mean residual " << s.mean_residual_px
      << " px, " << std::setprecision(1) << (s.seconds > 0 ? pairs / s.seconds : 0.0) << " frames/s (";
  bool first = true;
  for (const auto& [name, seconds] : s.mean_stage_s) {
    out << (first ? "" : ", ") << name << " " << std::setprecision(1) << seconds * 1e3 << " ms";
    first = false;
  }
  out << ")" << (s.interrupted ? ", interrupted" : "");
  return out.str();
}

}  // namespace sfvo::pipeline
