#include "sfvo/dataset/synthetic/kitti_writer.h"

#include "sfvo/core/atomic_file.h"
#include "sfvo/core/timer.h"
#include "sfvo/dataset/gt_codecs.h"
#include "sfvo/dataset/image_io.h"
#include "sfvo/dataset/synthetic/renderer.h"
#include "sfvo/dataset/synthetic/scene.h"
#include "sfvo/dataset/synthetic/sequence_setup.h"
#include "sfvo/dataset/synthetic/trajectory.h"

#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <filesystem>
#include <iomanip>

namespace sfvo::dataset::synthetic {
namespace {

namespace fs = std::filesystem;

constexpr double kFrameRateHz = 10.0;
constexpr double kGrayBaselineM = 0.537;
constexpr double kColorBaselineM = 0.532;
// Centre of cam2 in cam0 coordinates (KITTI: about 6 cm to the left, slightly up and back).
const Eigen::Vector3d kCam2InCam0(-0.0598, 0.0003, -0.0027);

std::string frame_name(int i, const char* ext) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%06d%s", i, ext);
  return buffer;
}

void write_row(std::ostream& out, const char* key, const Eigen::Matrix<double, 3, 4>& M) {
  out << key << ":";
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) out << " " << std::scientific << std::setprecision(12) << M(r, c);
  }
  out << "\n";
}

// P = K [I | t] with t = −(camera centre in cam0 coordinates), as rectified KITTI cameras share R.
Eigen::Matrix<double, 3, 4> projection(const Eigen::Matrix3d& K, const Eigen::Vector3d& centre_in_cam0) {
  Eigen::Matrix<double, 3, 4> P;
  P.leftCols<3>() = K;
  P.col(3) = K * (-centre_in_cam0) + Eigen::Vector3d::Zero();  // + 0 turns -0 into 0 in the file
  return P;
}

}  // namespace

SynthResult write_kitti_sequence(const SynthOptions& raw_options) {
  const SynthOptions options = raw_options.resolved();
  options.validate();
  Stopwatch clock;
  SynthResult result;
  const fs::path seq_dir = fs::path(options.out_dir) / "sequences" / options.sequence;
  const fs::path poses_dir = fs::path(options.out_dir) / "poses";
  result.sequence_dir = seq_dir.string();
  for (const char* sub : {"image_0", "image_1", "image_2", "image_3", "disp_2", "flow_fw", "flow_bw", "depth_2"}) {
    if (!options.gray && (std::string(sub) == "image_0" || std::string(sub) == "image_1")) continue;
    fs::create_directories(seq_dir / sub);
  }
  fs::create_directories(poses_dir);

  // KITTI's field of view at the requested size; square pixels, principal point near the centre.
  CameraModel camera;
  camera.width = options.width;
  camera.height = options.height;
  camera.fx = camera.fy = 718.856 * options.width / 1241.0;
  camera.cx = 607.1928 * options.width / 1241.0;
  camera.cy = 185.2157 * options.height / 376.0;
  Eigen::Matrix3d K;
  K << camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0;
  const Eigen::Vector3d c0 = Eigen::Vector3d::Zero();
  const Eigen::Vector3d c1(kGrayBaselineM, 0.0, 0.0);
  const Eigen::Vector3d c2 = kCam2InCam0;
  const Eigen::Vector3d c3 = kCam2InCam0 + Eigen::Vector3d(kColorBaselineM, 0.0, 0.0);

  write_file_atomically((seq_dir / "calib.txt").string(), [&](std::ostream& out) {
    write_row(out, "P0", projection(K, c0));
    write_row(out, "P1", projection(K, c1));
    write_row(out, "P2", projection(K, c2));
    write_row(out, "P3", projection(K, c3));
    // Velodyne (x forward, y left, z up) to cam0, as in the real files (unused by the loader).
    Eigen::Matrix<double, 3, 4> Tr;
    Tr << 0, -1, 0, 0.0, 0, 0, -1, -0.0800, 1, 0, 0, -0.2700;
    write_row(out, "Tr", Tr);
  });

  const double duration_s = options.frames / kFrameRateHz;
  const CarTrajectory trajectory(options.seed, duration_s + 10.0);
  const SequenceSetup setup = sequence_setup(options, duration_s);
  result.photo_textures = setup.textures->photo_count();
  const Scene scene = build_street_scene(trajectory, setup.scene, setup.textures);
  const RenderOptions& render_options = setup.render;

  const Eigen::Isometry3d T_w0_inv = trajectory.T_w_c0(0.0).inverse();  // files use world = cam0 at frame 0
  auto offset = [](const Eigen::Vector3d& centre) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = centre;
    return T;
  };
  const double colour_b_fx = camera.fx * kColorBaselineM;

  // Frame N's flow needs the render of N±1 only through the scene, so views are rendered once each.
  std::vector<double> times;
  for (int i = 0; i < options.frames; ++i) times.push_back(i / kFrameRateHz);
  for (int i = 0; i < options.frames; ++i) {
    const double t = times[static_cast<size_t>(i)];
    const Eigen::Isometry3d T_w_c0 = trajectory.T_w_c0(t);
    result.T_w_c0.push_back(T_w0_inv * T_w_c0);
    result.times_s.push_back(t);
    const RenderedView left = render_view(scene, camera, T_w_c0 * offset(c2), t, render_options);
    const RenderedView right = render_view(scene, camera, T_w_c0 * offset(c3), t, render_options);
    write_image((seq_dir / "image_2" / frame_name(i, ".png")).string(), left.image);
    write_image((seq_dir / "image_3" / frame_name(i, ".png")).string(), right.image);
    if (options.gray) {
      for (const auto& [sub, centre] : {std::pair{"image_0", c0}, std::pair{"image_1", c1}}) {
        const RenderedView view = render_view(scene, camera, T_w_c0 * offset(centre), t, render_options);
        cv::Mat gray;
        cv::cvtColor(view.image, gray, cv::COLOR_BGR2GRAY);
        write_image((seq_dir / sub / frame_name(i, ".png")).string(), gray);
      }
    }
    write_disparity_png((seq_dir / "disp_2" / frame_name(i, ".png")).string(),
                        ground_truth_disparity(left, colour_b_fx), cv::Mat());
    write_depth_npy((seq_dir / "depth_2" / frame_name(i, ".npy")).string(), left.depth);
    cv::Mat flow, valid;
    if (i + 1 < options.frames) {
      const double t_next = times[static_cast<size_t>(i) + 1];
      ground_truth_flow(scene, camera, left, t_next, trajectory.T_w_c0(t_next) * offset(c2), render_options, &flow, &valid);
      write_flow_png((seq_dir / "flow_fw" / frame_name(i, ".png")).string(), flow, valid);
    }
    if (i > 0) {
      const double t_prev = times[static_cast<size_t>(i) - 1];
      ground_truth_flow(scene, camera, left, t_prev, trajectory.T_w_c0(t_prev) * offset(c2), render_options, &flow, &valid);
      write_flow_png((seq_dir / "flow_bw" / frame_name(i, ".png")).string(), flow, valid);
    }
  }

  write_file_atomically((seq_dir / "times.txt").string(), [&](std::ostream& out) {
    for (const double t : times) out << std::scientific << std::setprecision(6) << t << "\n";
  });
  write_file_atomically((poses_dir / (options.sequence + ".txt")).string(), [&](std::ostream& out) {
    for (const auto& T : result.T_w_c0) {
      const Eigen::Matrix4d M = T.matrix();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 4; ++c) out << (r || c ? " " : "") << std::scientific << std::setprecision(12) << M(r, c);
      }
      out << "\n";
    }
  });
  result.seconds = clock.elapsed_s();
  return result;
}

}  // namespace sfvo::dataset::synthetic
