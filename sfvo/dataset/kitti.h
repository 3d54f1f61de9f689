#pragma once

#include "sfvo/dataset/image_io.h"
#include "sfvo/dataset/stereo_sequence.h"

#include <Eigen/Geometry>

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace sfvo::dataset {

/// Which KITTI stereo pair to read: gray cam0/cam1 (image_0, image_1) or colour cam2/cam3.
enum class KittiCamera { kGray, kColor };

/// The contents of a KITTI odometry calib.txt: the rectified projection matrices P0..P3 and, when
/// present, Tr (Velodyne to cam0).
struct KittiCalibration {
  std::array<Eigen::Matrix<double, 3, 4>, 4> P;
  std::optional<Eigen::Matrix<double, 3, 4>> Tr;

  /// Intrinsics of the pair's left camera and its baseline, from P = K [I | t]: t = K⁻¹ P[:, 3] and
  /// baseline = t_left.x − t_right.x. Throws InputError naming `source` for a non-positive baseline.
  StereoCamera stereo(KittiCamera camera, const std::string& source = "calib.txt") const;
  /// Pose of camera `index` (0..3) in cam0's frame: the rectified cameras share cam0's rotation and
  /// sit at −t_index. Frames: maps camera-`index` points into cam0.
  Eigen::Isometry3d T_c0_cam(int index) const;
};

/// Parses calib.txt. Throws InputError "path:line: ..." for a line with too few or too many numbers,
/// a non-number, or a missing P0..P3.
KittiCalibration read_kitti_calibration(const std::string& path);

/// Parses poses/SS.txt: one row-major 3x4 T_w_c0 per line. Throws InputError naming file and line.
std::vector<Eigen::Isometry3d> read_kitti_poses(const std::string& path);

/// Parses times.txt (seconds, one per line). Throws InputError naming file and line for a
/// non-number or a timestamp that goes backwards.
std::vector<double> read_kitti_times(const std::string& path);

/// A KITTI odometry sequence: root/sequences/SS/{image_0,image_1 | image_2,image_3, calib.txt,
/// times.txt} with optional root/poses/SS.txt (sequences 11-21 have none) and, for sequences made by
/// sfvo_synth, dense ground truth of cam2 (disp_2, flow_fw, flow_bw, depth_2).
/// Frames: T_w_c(i) is the pose of the chosen pair's left camera; for colour, cam0's poses are
/// moved to cam2's centre with the calibration (T_w_c2 = T_w_c0 · T_c0_c2).
class KittiSequence : public StereoSequence {
 public:
  /// Throws InputError naming the missing folder or file, or the file and line of bad content.
  KittiSequence(const std::string& root, const std::string& sequence, KittiCamera camera);

  std::string name() const override { return "kitti/" + sequence_; }
  size_t size() const override { return times_s_.size(); }
  StereoFrame frame(size_t i) const override;
  StereoCamera camera() const override { return camera_; }
  cv::Size image_size() const override { return size_; }
  int64_t timestamp_ns(size_t i) const override;
  bool has_ground_truth(size_t i) const override { return i < T_w_c_.size(); }
  Eigen::Isometry3d T_w_c(size_t i) const override;
  DenseGroundTruth dense_ground_truth(size_t i, unsigned fields = DenseGroundTruth::kAll) const override;
  std::vector<std::string> source_paths() const override { return source_paths_; }

  const KittiCalibration& calibration() const { return calibration_; }
  /// The image file of frame i (left or right).
  std::string image_path(size_t i, bool right) const;

 private:
  std::string sequence_dir_;
  std::string sequence_;
  KittiCamera which_;
  KittiCalibration calibration_;
  StereoCamera camera_;
  cv::Size size_;
  std::vector<double> times_s_;
  std::vector<Eigen::Isometry3d> T_w_c_;
  std::vector<std::string> source_paths_;
};

}  // namespace sfvo::dataset
