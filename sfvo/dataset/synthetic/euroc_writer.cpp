#include "sfvo/dataset/synthetic/euroc_writer.h"

#include "sfvo/core/atomic_file.h"
#include "sfvo/core/timer.h"
#include "sfvo/dataset/euroc.h"
#include "sfvo/dataset/gt_codecs.h"
#include "sfvo/dataset/image_io.h"
#include "sfvo/dataset/rectification.h"
#include "sfvo/dataset/synthetic/renderer.h"
#include "sfvo/dataset/synthetic/scene.h"
#include "sfvo/dataset/synthetic/sequence_setup.h"
#include "sfvo/dataset/synthetic/trajectory.h"

#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <iomanip>
#include <sstream>

namespace sfvo::dataset::synthetic {
namespace {

namespace fs = std::filesystem;

constexpr double kCameraRateHz = 20.0;
constexpr double kGroundTruthRateHz = 200.0;
constexpr int64_t kStartNs = 1403636579763555584;  // an epoch like the real recordings'

// The VI-Sensor's cameras as calibrated for EuRoC (752x480), scaled to the requested size.
struct RawCamera {
  double fu, fv, cu, cv;
  std::array<double, 4> distortion;
  double T_BS[12];
};
const RawCamera kCam0{458.654, 457.296, 367.215, 248.375, {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05},
                      {0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975, 0.999557249008,
                       0.0149672133247, 0.025715529948, -0.064676986768, -0.0257744366974, 0.00375618835797,
                       0.999660727178, 0.00981073058949}};
const RawCamera kCam1{457.587, 456.134, 379.999, 255.238, {-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05},
                      {0.0125552670891, -0.999755099723, 0.0182237714554, -0.0198435579556, 0.999598781151,
                       0.0130119051815, 0.0251588363115, 0.0453689425024, -0.0253898008918, 0.0179005838253,
                       0.999517347078, 0.00786212447038}};

Eigen::Isometry3d T_BS_of(const RawCamera& c) {
  Eigen::Matrix3d R;
  R << c.T_BS[0], c.T_BS[1], c.T_BS[2], c.T_BS[4], c.T_BS[5], c.T_BS[6], c.T_BS[8], c.T_BS[9], c.T_BS[10];
  // The published matrices are orthonormal to about 1e-6 only; the generator uses an exact rotation.
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(c.T_BS[3], c.T_BS[7], c.T_BS[11]);
  return T;
}

CameraModel model_of(const RawCamera& c, int width, int height) {
  CameraModel m;
  m.width = width;
  m.height = height;
  const double sx = width / 752.0, sy = height / 480.0;
  m.fx = c.fu * sx;
  m.fy = c.fv * sy;
  m.cx = (c.cu + 0.5) * sx - 0.5;
  m.cy = (c.cv + 0.5) * sy - 0.5;
  m.distortion = c.distortion;
  return m;
}

void write_sensor_yaml(const fs::path& path, const std::string& comment, const CameraModel& m, const Eigen::Isometry3d& T_BS) {
  write_file_atomically(path.string(), [&](std::ostream& out) {
    out << std::setprecision(17);
    out << "%YAML:1.0\n# General sensor definitions.\nsensor_type: camera\ncomment: " << comment
        << "\n\n# Sensor extrinsics wrt. the body-frame.\nT_BS:\n  cols: 4\n  rows: 4\n  data: [";
    const Eigen::Matrix4d M = T_BS.matrix();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) out << M(r, c) << (r == 3 && c == 3 ? "]\n" : (c == 3 ? ",\n         " : ", "));
    }
    out << "\n# Camera specific definitions.\nrate_hz: " << kCameraRateHz << "\nresolution: [" << m.width << ", "
        << m.height << "]\ncamera_model: pinhole\nintrinsics: [" << m.fx << ", " << m.fy << ", " << m.cx << ", " << m.cy
        << "] #fu, fv, cu, cv\ndistortion_model: radial-tangential\ndistortion_coefficients: [" << m.distortion[0]
        << ", " << m.distortion[1] << ", " << m.distortion[2] << ", " << m.distortion[3] << "]\n\n";
  });
}

}  // namespace

SynthResult write_euroc_sequence(const SynthOptions& raw_options) {
  const SynthOptions options = raw_options.resolved();
  options.validate();
  Stopwatch clock;
  SynthResult result;
  const fs::path mav0 = fs::path(options.out_dir) / options.sequence / "mav0";
  result.sequence_dir = mav0.string();
  for (const char* sub : {"cam0/data", "cam1/data", "state_groundtruth_estimate0"}) fs::create_directories(mav0 / sub);

  const CameraModel cam0 = model_of(kCam0, options.width, options.height);
  const CameraModel cam1 = model_of(kCam1, options.width, options.height);
  const Eigen::Isometry3d T_BS0 = T_BS_of(kCam0), T_BS1 = T_BS_of(kCam1);
  write_sensor_yaml(mav0 / "cam0" / "sensor.yaml", "VI-Sensor cam0 (MT9M034), sfvo_synth", cam0, T_BS0);
  write_sensor_yaml(mav0 / "cam1" / "sensor.yaml", "VI-Sensor cam1 (MT9M034), sfvo_synth", cam1, T_BS1);

  // The dense ground truth belongs to the rectified cam0 that a loader computes from the files just
  // written, so the rectification is computed from them rather than from the numbers above.
  const EurocCameraInfo read0 = read_euroc_sensor_yaml((mav0 / "cam0" / "sensor.yaml").string());
  const EurocCameraInfo read1 = read_euroc_sensor_yaml((mav0 / "cam1" / "sensor.yaml").string());
  const StereoRectifier rectifier(read0.model, read1.model, read0.T_BS.inverse() * read1.T_BS,
                                  (mav0 / "cam1" / "sensor.yaml").string());
  const StereoCamera& rectified = rectifier.camera();
  CameraModel rect_cam;
  rect_cam.width = read0.model.size.width;
  rect_cam.height = read0.model.size.height;
  rect_cam.fx = rectified.fx;
  rect_cam.fy = rectified.fy;
  rect_cam.cx = rectified.cx;
  rect_cam.cy = rectified.cy;
  const Eigen::Isometry3d T_c0_rect = rectifier.T_raw_rect_left();
  const fs::path dense = mav0 / "dense_ground_truth";
  for (const char* sub : {"disparity", "flow_fw", "flow_bw", "depth"}) fs::create_directories(dense / sub);
  write_dense_ground_truth_camera((dense / "rectified_camera.yaml").string(),
                                  {read0.model.size, rectified});

  const double duration_s = (options.frames - 1) / kCameraRateHz;
  const HandheldTrajectory trajectory(options.seed, Eigen::Vector3d(0.0, -1.2, 0.0), Eigen::Vector3d(1.6, 0.4, 1.4));
  const SequenceSetup setup = sequence_setup(options, duration_s);
  result.photo_textures = setup.textures->photo_count();
  const Scene scene = build_room_scene(trajectory, setup.scene, setup.textures);
  const RenderOptions& render_options = setup.render;

  // Ground truth lives in a z-up world (as the Vicon/Leica frames of the real recordings).
  Eigen::Isometry3d T_gt_scene = Eigen::Isometry3d::Identity();
  T_gt_scene.linear() << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  const Eigen::Isometry3d T_S0_B = T_BS0.inverse();
  auto T_gt_b = [&](double t) { return T_gt_scene * trajectory.T_w_c0(t) * T_S0_B; };

  std::ostringstream csv0, csv1;
  csv0 << "#timestamp [ns],filename\n";
  csv1 << "#timestamp [ns],filename\n";
  const Eigen::Isometry3d T_c0_c1 = T_BS0.inverse() * T_BS1;
  for (int i = 0; i < options.frames; ++i) {
    const int64_t ns = kStartNs + static_cast<int64_t>(i) * static_cast<int64_t>(1e9 / kCameraRateHz);
    const double t = i / kCameraRateHz;
    const Eigen::Isometry3d T_w_c0 = trajectory.T_w_c0(t);
    result.T_w_c0.push_back(T_gt_scene * T_w_c0);
    result.times_s.push_back(t);
    const std::string name = std::to_string(ns) + ".png";
    for (int c = 0; c < 2; ++c) {
      const RenderedView view =
          render_view(scene, c == 0 ? cam0 : cam1, c == 0 ? T_w_c0 : T_w_c0 * T_c0_c1, t, render_options);
      cv::Mat gray;
      cv::cvtColor(view.image, gray, cv::COLOR_BGR2GRAY);
      write_image((mav0 / (c == 0 ? "cam0" : "cam1") / "data" / name).string(), gray);
    }
    const RenderedView rect_view = render_view(scene, rect_cam, T_w_c0 * T_c0_rect, t, render_options);
    write_disparity_png((dense / "disparity" / name).string(),
                        ground_truth_disparity(rect_view, rectified.fx * rectified.baseline_m), cv::Mat());
    write_depth_npy((dense / "depth" / (std::to_string(ns) + ".npy")).string(), rect_view.depth);
    for (const int step : {1, -1}) {
      if (i + step < 0 || i + step >= options.frames) continue;
      const double t_other = (i + step) / kCameraRateHz;
      cv::Mat flow, valid;
      ground_truth_flow(scene, rect_cam, rect_view, t_other, trajectory.T_w_c0(t_other) * T_c0_rect, render_options,
                        &flow, &valid);
      write_flow_png((dense / (step > 0 ? "flow_fw" : "flow_bw") / name).string(), flow, valid);
    }
    csv0 << ns << "," << name << "\n";
    csv1 << ns << "," << name << "\n";
  }
  write_file_atomically((mav0 / "cam0" / "data.csv").string(), [&](std::ostream& out) { out << csv0.str(); });
  write_file_atomically((mav0 / "cam1" / "data.csv").string(), [&](std::ostream& out) { out << csv1.str(); });

  // 200 Hz body poses, starting just after the first image (as in the real recordings, where the
  // cameras run before the motion capture locks on) and ending after the last one.
  write_file_atomically((mav0 / "state_groundtruth_estimate0" / "data.csv").string(), [&](std::ostream& out) {
    out << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
           "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
           "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n";
    const int64_t step_ns = static_cast<int64_t>(1e9 / kGroundTruthRateHz);
    const int64_t first_ns = static_cast<int64_t>(1e9 / kCameraRateHz) - step_ns / 2;
    const int64_t last_ns = static_cast<int64_t>(duration_s * 1e9) + 10 * step_ns;
    out << std::setprecision(17);
    for (int64_t rel = first_ns; rel <= last_ns; rel += step_ns) {
      const double t = rel * 1e-9;
      const Eigen::Isometry3d T = T_gt_b(t);
      const Eigen::Quaterniond q(T.linear());
      const Eigen::Vector3d v = (T_gt_b(t + 1e-4).translation() - T_gt_b(t - 1e-4).translation()) / 2e-4;
      out << kStartNs + rel << "," << T.translation().x() << "," << T.translation().y() << "," << T.translation().z()
          << "," << q.w() << "," << q.x() << "," << q.y() << "," << q.z() << "," << v.x() << "," << v.y() << "," << v.z()
          << ",-0.002229,0.020700,0.076350,-0.012492,0.547666,0.069073\n";
    }
  });
  result.seconds = clock.elapsed_s();
  return result;
}

}  // namespace sfvo::dataset::synthetic
