#pragma once

#include "sfvo/dataset/ground_truth.h"
#include "sfvo/dataset/rectification.h"
#include "sfvo/dataset/stereo_sequence.h"

#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <vector>

namespace sfvo::dataset {

/// A camera's sensor.yaml of the EuRoC MAV (ASL) format. Frames: T_BS maps sensor (camera) points
/// into the body (IMU) frame.
struct EurocCameraInfo {
  RawCameraModel model;
  Eigen::Isometry3d T_BS = Eigen::Isometry3d::Identity();
  double rate_hz = 0.0;
};

/// Parses sensor.yaml with yaml-cpp (the OpenCV-style "%YAML:1.0" first line is accepted). Throws
/// InputError "path:line: expected ..., got ..." naming the key for a missing key, a wrong count,
/// a non-number or NaN, an unsupported camera or distortion model, or a T_BS that is not rigid.
EurocCameraInfo read_euroc_sensor_yaml(const std::string& path);

/// The rectified left camera that a sequence's dense ground truth belongs to: the file
/// mav0/dense_ground_truth/rectified_camera.yaml, which sfvo_synth writes beside that ground truth
/// (the real recordings have neither). Units: pixels at `size`, metres.
struct DenseGroundTruthCamera {
  cv::Size size;
  StereoCamera camera;
};

/// Throws InputError "path:line: expected ..." naming the key for a missing key, a non-number,
/// a resolution out of range, or a non-positive focal length or baseline.
DenseGroundTruthCamera read_dense_ground_truth_camera(const std::string& path);
/// Writes the file read_dense_ground_truth_camera reads, atomically, to 17 digits.
void write_dense_ground_truth_camera(const std::string& path, const DenseGroundTruthCamera& rectified);

/// One line of cam*/data.csv.
struct EurocImage {
  int64_t timestamp_ns = 0;
  std::string path;
};

/// Parses cam*/data.csv ("#timestamp [ns],filename"); paths are resolved under the data/ folder
/// beside it. Throws InputError naming file and line for bad lines, timestamps that do not increase,
/// or a listed image that does not exist.
std::vector<EurocImage> read_euroc_image_list(const std::string& path);

/// An EuRoC MAV sequence root/SS/mav0 (cam0, cam1, state_groundtruth_estimate0), rectified with
/// OpenCV once per sequence. Frames: T_w_c(i) is the rectified left camera in the ground-truth world,
/// T_w_b(t) · T_BS(cam0) · T_cam0_rect, with the body pose interpolated (slerp) at the image time;
/// frames outside ground-truth coverage have none (they are run but not evaluated).
///
/// Dense ground truth (sfvo_synth's extension of the layout) lives in mav0/dense_ground_truth:
/// disparity/, flow_fw/, flow_bw/ (KITTI-2015 PNGs) and depth/ (.npy), one file per cam0 image of
/// the same name, all on the rectified left image. It is used only when its rectified_camera.yaml
/// matches the rectification computed here; otherwise the constructor throws InputError naming it.
class EurocSequence : public StereoSequence {
 public:
  EurocSequence(const std::string& root, const std::string& sequence);

  std::string name() const override { return "euroc/" + sequence_; }
  size_t size() const override { return left_.size(); }
  StereoFrame frame(size_t i) const override;
  StereoCamera camera() const override { return rectifier_->camera(); }
  cv::Size image_size() const override { return size_; }
  int64_t timestamp_ns(size_t i) const override { return left_.at(i).timestamp_ns; }
  bool has_ground_truth(size_t i) const override { return i < T_w_c_.size() && T_w_c_[i].has_value(); }
  Eigen::Isometry3d T_w_c(size_t i) const override;
  DenseGroundTruth dense_ground_truth(size_t i, unsigned fields = DenseGroundTruth::kAll) const override;
  std::vector<std::string> source_paths() const override { return source_paths_; }

  const StereoRectifier& rectifier() const { return *rectifier_; }
  const EurocCameraInfo& cam0() const { return cam0_; }
  const EurocCameraInfo& cam1() const { return cam1_; }

 private:
  std::string sequence_;
  EurocCameraInfo cam0_, cam1_;
  std::unique_ptr<StereoRectifier> rectifier_;
  cv::Size size_;
  std::vector<EurocImage> left_, right_;
  std::vector<std::optional<Eigen::Isometry3d>> T_w_c_;
  std::string dense_dir_;  // empty: no dense ground truth
  std::vector<std::string> source_paths_;
};

}  // namespace sfvo::dataset
