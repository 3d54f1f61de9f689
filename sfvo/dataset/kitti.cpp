#include "sfvo/dataset/kitti.h"

#include "sfvo/core/error.h"
#include "sfvo/dataset/text_parsing.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace sfvo::dataset {
namespace {

namespace fs = std::filesystem;

Eigen::Matrix<double, 3, 4> parse_3x4(const std::vector<std::string>& fields, size_t first, const std::string& path,
                                      long line, const std::string& what) {
  if (fields.size() - first != 12) {
    throw_input_error(path, line, "12 numbers for " + what, std::to_string(fields.size() - first));
  }
  Eigen::Matrix<double, 3, 4> M;
  for (int k = 0; k < 12; ++k) M(k / 4, k % 4) = parse_double(fields[first + k], path, line, "a number in " + what);
  return M;
}

std::string frame_file(const fs::path& dir, size_t i, const char* ext) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06zu%s", i, ext);
  return (dir / name).string();
}

}  // namespace

KittiCalibration read_kitti_calibration(const std::string& path) {
  KittiCalibration calib;
  std::array<bool, 4> seen{false, false, false, false};
  for (const auto& line : read_lines(path)) {
    const size_t colon = line.text.find(':');
    if (colon == std::string::npos) throw_input_error(path, line.number, "'KEY: numbers'", "'" + line.text + "'");
    const std::string key = trim(line.text.substr(0, colon));
    const auto fields = split(line.text.substr(colon + 1), " \t");
    if (key.size() == 2 && key[0] == 'P' && key[1] >= '0' && key[1] <= '3') {
      const int index = key[1] - '0';
      calib.P[static_cast<size_t>(index)] = parse_3x4(fields, 0, path, line.number, key);
      seen[static_cast<size_t>(index)] = true;
    } else if (key == "Tr" || key == "Tr_velo_to_cam") {
      calib.Tr = parse_3x4(fields, 0, path, line.number, key);
    }
  }
  for (int i = 0; i < 4; ++i) {
    if (!seen[static_cast<size_t>(i)]) throw_input_error(path, 0, "a line 'P" + std::to_string(i) + ": ...'", "none");
    const auto& P = calib.P[static_cast<size_t>(i)];
    if (!(P(0, 0) > 0.0) || !(P(1, 1) > 0.0) || P(2, 2) != 1.0) {
      throw_input_error(path, 0, "P" + std::to_string(i) + " = K [I | t] with fx, fy > 0 and P(2,2) = 1",
                        "fx " + std::to_string(P(0, 0)) + ", fy " + std::to_string(P(1, 1)));
    }
  }
  return calib;
}

StereoCamera KittiCalibration::stereo(KittiCamera camera, const std::string& source) const {
  const int left = camera == KittiCamera::kGray ? 0 : 2;
  const auto& PL = P[static_cast<size_t>(left)];
  const auto& PR = P[static_cast<size_t>(left + 1)];
  const Eigen::Vector3d tL = PL.leftCols<3>().inverse() * PL.col(3);
  const Eigen::Vector3d tR = PR.leftCols<3>().inverse() * PR.col(3);
  StereoCamera out;
  out.fx = PL(0, 0);
  out.fy = PL(1, 1);
  out.cx = PL(0, 2);
  out.cy = PL(1, 2);
  out.baseline_m = tL.x() - tR.x();
  if (!(out.baseline_m > 0.0)) {
    throw_input_error(source, 0, "a right camera to the right of the left one (baseline > 0)",
                      "baseline " + std::to_string(out.baseline_m) + " m");
  }
  return out;
}

Eigen::Isometry3d KittiCalibration::T_c0_cam(int index) const {
  const auto& Pi = P.at(static_cast<size_t>(index));
  const Eigen::Vector3d t = Pi.leftCols<3>().inverse() * Pi.col(3);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = -t;
  return T;
}

std::vector<Eigen::Isometry3d> read_kitti_poses(const std::string& path) {
  std::vector<Eigen::Isometry3d> poses;
  for (const auto& line : read_lines(path)) {
    const auto M = parse_3x4(split(line.text, " \t"), 0, path, line.number, "a 3x4 pose");
    const Eigen::Matrix3d R = M.leftCols<3>();
    if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 || R.determinant() < 0.0) {
      throw_input_error(path, line.number, "a rotation matrix (R^T R = I, det +1)", "a non-orthonormal 3x3 block");
    }
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = M.col(3);
    poses.push_back(T);
  }
  return poses;
}

std::vector<double> read_kitti_times(const std::string& path) {
  std::vector<double> times;
  long previous_line = 0;
  for (const auto& line : read_lines(path)) {
    const double t = parse_double(line.text, path, line.number, "a timestamp in seconds");
    if (!times.empty() && t <= times.back()) {
      throw_input_error(path, line.number, "timestamps increasing after " + std::to_string(times.back()) +
                                               " (line " + std::to_string(previous_line) + ")",
                        std::to_string(t));
    }
    times.push_back(t);
    previous_line = line.number;
  }
  if (times.empty()) throw_input_error(path, 0, "at least one timestamp", "an empty file");
  return times;
}

KittiSequence::KittiSequence(const std::string& root, const std::string& sequence, KittiCamera camera)
    : sequence_(sequence), which_(camera) {
  const fs::path seq_dir = fs::path(root) / "sequences" / sequence;
  sequence_dir_ = seq_dir.string();
  if (!fs::is_directory(seq_dir)) throw_input_error(sequence_dir_, "KITTI sequence folder not found");
  const char* left_dir = camera == KittiCamera::kGray ? "image_0" : "image_2";
  const char* right_dir = camera == KittiCamera::kGray ? "image_1" : "image_3";
  for (const char* sub : {left_dir, right_dir}) {
    if (!fs::is_directory(seq_dir / sub)) throw_input_error((seq_dir / sub).string(), "image folder not found");
  }
  calibration_ = read_kitti_calibration((seq_dir / "calib.txt").string());
  camera_ = calibration_.stereo(camera, (seq_dir / "calib.txt").string());
  times_s_ = read_kitti_times((seq_dir / "times.txt").string());
  source_paths_ = {(seq_dir / "calib.txt").string(), (seq_dir / "times.txt").string(), (seq_dir / left_dir).string(),
                   (seq_dir / right_dir).string()};
  for (size_t i = 0; i < times_s_.size(); ++i) {
    for (const bool right : {false, true}) {
      const std::string path = image_path(i, right);
      if (!fs::is_regular_file(path)) {
        throw_input_error(path, "missing frame " + std::to_string(i) + " of " + std::to_string(times_s_.size()) +
                                    " listed in times.txt");
      }
    }
  }
  size_ = read_image(image_path(0, false), ColorMode::kGray).size();

  const fs::path poses_path = fs::path(root) / "poses" / (sequence + ".txt");
  if (fs::exists(poses_path)) {
    source_paths_.push_back(poses_path.string());
    const auto T_w_c0 = read_kitti_poses(poses_path.string());
    if (T_w_c0.size() != times_s_.size()) {
      throw_input_error(poses_path.string(), 0, std::to_string(times_s_.size()) + " poses (one per line of times.txt)",
                        std::to_string(T_w_c0.size()));
    }
    const Eigen::Isometry3d T_c0_c = calibration_.T_c0_cam(camera == KittiCamera::kGray ? 0 : 2);
    for (const auto& T : T_w_c0) T_w_c_.push_back(T * T_c0_c);
  }
}

std::string KittiSequence::image_path(size_t i, bool right) const {
  const char* sub = which_ == KittiCamera::kGray ? (right ? "image_1" : "image_0") : (right ? "image_3" : "image_2");
  return frame_file(fs::path(sequence_dir_) / sub, i, ".png");
}

int64_t KittiSequence::timestamp_ns(size_t i) const { return std::llround(times_s_.at(i) * 1e9); }

StereoFrame KittiSequence::frame(size_t i) const {
  if (i >= size()) throw std::out_of_range("KittiSequence::frame: index " + std::to_string(i) + " of " + std::to_string(size()));
  const ColorMode mode = which_ == KittiCamera::kGray ? ColorMode::kGray : ColorMode::kColor;
  StereoFrame out;
  out.left = read_image(image_path(i, false), mode);
  out.right = read_image(image_path(i, true), mode);
  for (const bool right : {false, true}) {
    const cv::Mat& image = right ? out.right : out.left;
    if (image.size() != size_) {
      throw_input_error(image_path(i, right), 0,
                        "the sequence's image size " + std::to_string(size_.width) + "x" + std::to_string(size_.height) +
                            " (of frame 0)",
                        std::to_string(image.cols) + "x" + std::to_string(image.rows));
    }
  }
  out.timestamp_ns = timestamp_ns(i);
  return out;
}

Eigen::Isometry3d KittiSequence::T_w_c(size_t i) const {
  if (i >= T_w_c_.size()) throw std::out_of_range(name() + ": no ground-truth pose for frame " + std::to_string(i));
  return T_w_c_[i];
}

DenseGroundTruth KittiSequence::dense_ground_truth(size_t i, unsigned fields) const {
  DenseGroundTruth gt;
  // The synthetic ground truth belongs to cam2, so the gray pair has none.
  if (which_ != KittiCamera::kColor) return gt;
  const fs::path dir(sequence_dir_);
  auto load = [&](const char* sub, const char* ext, auto reader) {
    return read_field_if_present(frame_file(dir / sub, i, ext), size_, reader);
  };
  if (fields & DenseGroundTruth::kDisparity) gt.disparity = load("disp_2", ".png", read_disparity_png);
  if (fields & DenseGroundTruth::kFlowForward) gt.flow_fw = load("flow_fw", ".png", read_flow_png);
  if (fields & DenseGroundTruth::kFlowBackward) gt.flow_bw = load("flow_bw", ".png", read_flow_png);
  if (fields & DenseGroundTruth::kDepth) {
    gt.depth = load("depth_2", ".npy", read_depth);
    if (!gt.depth) gt.depth = load("depth_2", ".pfm", read_depth);
  }
  return gt;
}

}  // namespace sfvo::dataset
