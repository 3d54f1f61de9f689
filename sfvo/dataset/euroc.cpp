#include "sfvo/dataset/euroc.h"

#include "sfvo/core/atomic_file.h"
#include "sfvo/core/error.h"
#include "sfvo/dataset/image_io.h"
#include "sfvo/dataset/text_parsing.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace sfvo::dataset {
namespace {

namespace fs = std::filesystem;

// Lines in yaml-cpp marks are 0-based.
long line_of(const YAML::Node& node) { return node.Mark().line >= 0 ? node.Mark().line + 1 : 0; }

YAML::Node require(const YAML::Node& parent, const std::string& key, const std::string& path) {
  // yaml-cpp throws on a key lookup in a scalar or a list.
  if (!parent.IsMap()) throw_input_error(path, line_of(parent), "a map with a key '" + key + "'", "a scalar or list");
  const YAML::Node node = parent[key];
  if (!node) throw_input_error(path, line_of(parent), "a key '" + key + "'", "none");
  return node;
}

std::vector<double> numbers(const YAML::Node& parent, const std::string& key, size_t count, const std::string& path) {
  const YAML::Node node = require(parent, key, path);
  if (!node.IsSequence() || node.size() != count) {
    throw_input_error(path, line_of(node), std::to_string(count) + " numbers for " + key,
                      node.IsSequence() ? std::to_string(node.size()) : "a non-list");
  }
  std::vector<double> out;
  for (size_t i = 0; i < count; ++i) {
    double v = 0.0;
    try {
      v = node[i].as<double>();
    } catch (const YAML::Exception&) {
      throw_input_error(path, line_of(node[i]), "a number in " + key, "'" + node[i].Scalar() + "'");
    }
    if (!std::isfinite(v)) throw_input_error(path, line_of(node[i]), "a finite number in " + key, node[i].Scalar());
    out.push_back(v);
  }
  return out;
}

double number(const YAML::Node& parent, const std::string& key, const std::string& path) {
  const YAML::Node node = require(parent, key, path);
  double v = 0.0;
  try {
    v = node.as<double>();
  } catch (const YAML::Exception&) {
    throw_input_error(path, line_of(node), "a number for " + key, node.IsScalar() ? "'" + node.Scalar() + "'" : "a list or map");
  }
  if (!std::isfinite(v)) throw_input_error(path, line_of(node), "a finite number for " + key, node.Scalar());
  return v;
}

// The `resolution` entry's two numbers as an image size, within what an image can have.
cv::Size image_size(const std::vector<double>& resolution, const YAML::Node& root, const std::string& path) {
  if (!(resolution[0] >= 1 && resolution[1] >= 1 && resolution[0] <= 65536 && resolution[1] <= 65536)) {
    throw_input_error(path, line_of(root["resolution"]), "a positive resolution", std::to_string(resolution[0]));
  }
  return cv::Size(static_cast<int>(resolution[0]), static_cast<int>(resolution[1]));
}

std::string text(const YAML::Node& parent, const std::string& key, const std::string& path) {
  const YAML::Node node = require(parent, key, path);
  if (!node.IsScalar()) throw_input_error(path, line_of(node), "a string for " + key, "a list or map");
  return node.Scalar();
}

// The camera of a parsed sensor.yaml, checked key by key.
EurocCameraInfo camera_info(const YAML::Node& root, const std::string& path) {
  EurocCameraInfo info;
  const YAML::Node T_BS = require(root, "T_BS", path);
  const auto rows = numbers(T_BS, "data", 16, path);
  if (T_BS["rows"] && T_BS["cols"] && (T_BS["rows"].as<std::string>() != "4" || T_BS["cols"].as<std::string>() != "4")) {
    throw_input_error(path, line_of(T_BS), "T_BS with rows: 4, cols: 4", T_BS["rows"].Scalar() + "x" + T_BS["cols"].Scalar());
  }
  Eigen::Matrix4d M;
  for (int k = 0; k < 16; ++k) M(k / 4, k % 4) = rows[static_cast<size_t>(k)];
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 || R.determinant() < 0.0 ||
      (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9) {
    throw_input_error(path, line_of(T_BS), "T_BS a rigid transform (orthonormal R, last row 0 0 0 1)", "another matrix");
  }
  // Published extrinsics are orthonormal to ~1e-6; re-orthonormalize so poses stay rigid.
  info.T_BS.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  info.T_BS.translation() = M.topRightCorner<3, 1>();
  const auto intrinsics = numbers(root, "intrinsics", 4, path);
  const auto distortion = numbers(root, "distortion_coefficients", 4, path);
  const auto resolution = numbers(root, "resolution", 2, path);
  const std::string model = text(root, "camera_model", path);
  const std::string distortion_model = text(root, "distortion_model", path);
  if (model != "pinhole") throw_input_error(path, line_of(root["camera_model"]), "camera_model pinhole", model);
  if (distortion_model != "radial-tangential" && distortion_model != "radtan") {
    throw_input_error(path, line_of(root["distortion_model"]), "distortion_model radial-tangential", distortion_model);
  }
  if (!(intrinsics[0] > 0.0 && intrinsics[1] > 0.0)) {
    throw_input_error(path, line_of(root["intrinsics"]), "positive fu, fv", std::to_string(intrinsics[0]));
  }
  info.model.size = image_size(resolution, root, path);
  info.model.fx = intrinsics[0];
  info.model.fy = intrinsics[1];
  info.model.cx = intrinsics[2];
  info.model.cy = intrinsics[3];
  for (size_t k = 0; k < 4; ++k) info.model.distortion[k] = distortion[k];
  if (const YAML::Node rate = root["rate_hz"]) {
    try {
      info.rate_hz = rate.as<double>();
    } catch (const YAML::Exception&) {
      throw_input_error(path, line_of(rate), "a number for rate_hz", "'" + rate.Scalar() + "'");
    }
    if (!std::isfinite(info.rate_hz) || info.rate_hz <= 0.0) {
      throw_input_error(path, line_of(rate), "a positive rate_hz", rate.Scalar());
    }
  }
  return info;
}

// Ground truth made for another rectification (another OpenCV, edited calibration) would be wrong
// by whole pixels without any error, so it is refused. 1e-3 px allows printing and platform noise.
void check_same_rectification(const DenseGroundTruthCamera& written, const cv::Size& size, const StereoCamera& here,
                              const std::string& path) {
  const StereoCamera& w = written.camera;
  const double worst = std::max({std::abs(w.fx - here.fx), std::abs(w.fy - here.fy), std::abs(w.cx - here.cx),
                                 std::abs(w.cy - here.cy)});
  if (written.size != size || worst > 1e-3 || std::abs(w.baseline_m - here.baseline_m) > 1e-6 * here.baseline_m) {
    std::ostringstream expected, got;
    expected << std::setprecision(9) << "the rectification of sensor.yaml: " << size.width << "x" << size.height
             << ", fx fy cx cy " << here.fx << " " << here.fy << " " << here.cx << " " << here.cy << ", baseline "
             << here.baseline_m << " m";
    got << std::setprecision(9) << written.size.width << "x" << written.size.height << ", fx fy cx cy " << w.fx << " "
        << w.fy << " " << w.cx << " " << w.cy << ", baseline " << w.baseline_m << " m";
    throw_input_error(path, 0, expected.str(), got.str());
  }
}

// Reads and parses a YAML file of the layout. The real files start with OpenCV's "%YAML:1.0", which
// is no YAML directive; it is commented out so that line numbers stay those of the file.
YAML::Node load_yaml(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw_input_error(path, what + " not found");
  std::stringstream buffer;
  buffer << in.rdbuf();
  std::string content = buffer.str();
  if (content.rfind("%YAML:", 0) == 0) content.insert(0, "#");
  YAML::Node root;
  try {
    root = YAML::Load(content);
  } catch (const YAML::Exception& e) {
    throw_input_error(path, e.mark.line >= 0 ? e.mark.line + 1 : 0, "valid YAML", e.msg);
  }
  if (!root.IsMap()) throw_input_error(path, 0, "a YAML map", "another document");
  return root;
}

}  // namespace

EurocCameraInfo read_euroc_sensor_yaml(const std::string& path) {
  const YAML::Node root = load_yaml(path, "sensor.yaml");
  try {
    return camera_info(root, path);
  } catch (const YAML::Exception& e) {
    // What the checks in camera_info do not foresee (found by fuzz/fuzz_text_inputs.cpp) still names the file.
    throw_input_error(path, e.mark.line >= 0 ? e.mark.line + 1 : 0, "a sensor.yaml of the EuRoC layout", e.msg);
  }
}

DenseGroundTruthCamera read_dense_ground_truth_camera(const std::string& path) {
  const YAML::Node root = load_yaml(path, "rectified_camera.yaml");
  try {
    const auto resolution = numbers(root, "resolution", 2, path);
    const auto intrinsics = numbers(root, "intrinsics", 4, path);
    const double baseline = number(root, "baseline_m", path);
    const cv::Size size = image_size(resolution, root, path);
    if (!(intrinsics[0] > 0.0 && intrinsics[1] > 0.0 && baseline > 0.0)) {
      throw_input_error(path, line_of(root["intrinsics"]), "positive fx, fy and baseline_m",
                        std::to_string(intrinsics[0]) + ", " + std::to_string(intrinsics[1]) + ", " +
                            std::to_string(baseline));
    }
    DenseGroundTruthCamera out;
    out.size = size;
    out.camera.fx = intrinsics[0];
    out.camera.fy = intrinsics[1];
    out.camera.cx = intrinsics[2];
    out.camera.cy = intrinsics[3];
    out.camera.baseline_m = baseline;
    return out;
  } catch (const YAML::Exception& e) {
    throw_input_error(path, e.mark.line >= 0 ? e.mark.line + 1 : 0, "a rectified_camera.yaml", e.msg);
  }
}

void write_dense_ground_truth_camera(const std::string& path, const DenseGroundTruthCamera& rectified) {
  write_file_atomically(path, [&](std::ostream& out) {
    const StereoCamera& c = rectified.camera;
    out << std::setprecision(17)
        << "# The rectified cam0 (OpenCV stereoRectify, alpha 0) that the dense ground truth beside this file\n"
           "# belongs to; a loader whose rectification differs must not use it.\nresolution: ["
        << rectified.size.width << ", " << rectified.size.height << "]\nintrinsics: [" << c.fx << ", " << c.fy << ", "
        << c.cx << ", " << c.cy << "] #fx, fy, cx, cy\nbaseline_m: " << c.baseline_m << "\n";
  });
}

std::vector<EurocImage> read_euroc_image_list(const std::string& path) {
  const fs::path data_dir = fs::path(path).parent_path() / "data";
  std::vector<EurocImage> images;
  for (const auto& line : read_lines(path)) {
    if (trim(line.text)[0] == '#') continue;
    const auto fields = split(line.text, ",");
    if (fields.size() != 2) throw_input_error(path, line.number, "'timestamp,filename'", "'" + line.text + "'");
    EurocImage image;
    image.timestamp_ns = parse_int64(fields[0], path, line.number, "a timestamp in nanoseconds");
    image.path = (data_dir / trim(fields[1])).string();
    if (!images.empty() && image.timestamp_ns <= images.back().timestamp_ns) {
      throw_input_error(path, line.number, "timestamps increasing after " + std::to_string(images.back().timestamp_ns),
                        std::to_string(image.timestamp_ns));
    }
    if (!fs::is_regular_file(image.path)) throw_input_error(path, line.number, "an existing image", image.path + " is missing");
    images.push_back(image);
  }
  if (images.empty()) throw_input_error(path, 0, "at least one image", "none");
  return images;
}

EurocSequence::EurocSequence(const std::string& root, const std::string& sequence) : sequence_(sequence) {
  const fs::path mav0 = fs::path(root) / sequence / "mav0";
  if (!fs::is_directory(mav0)) throw_input_error(mav0.string(), "EuRoC sequence folder (SS/mav0) not found");
  for (const char* cam : {"cam0", "cam1"}) {
    if (!fs::is_directory(mav0 / cam)) throw_input_error((mav0 / cam).string(), "camera folder not found");
  }
  cam0_ = read_euroc_sensor_yaml((mav0 / "cam0" / "sensor.yaml").string());
  cam1_ = read_euroc_sensor_yaml((mav0 / "cam1" / "sensor.yaml").string());
  size_ = cam0_.model.size;
  const Eigen::Isometry3d T_c0_c1 = cam0_.T_BS.inverse() * cam1_.T_BS;
  rectifier_ = std::make_unique<StereoRectifier>(cam0_.model, cam1_.model, T_c0_c1, (mav0 / "cam1" / "sensor.yaml").string());

  // Stereo pairs are the timestamps both cameras have (the cameras are hardware-triggered together).
  const auto all_left = read_euroc_image_list((mav0 / "cam0" / "data.csv").string());
  const auto all_right = read_euroc_image_list((mav0 / "cam1" / "data.csv").string());
  size_t r = 0;
  for (const auto& image : all_left) {
    while (r < all_right.size() && all_right[r].timestamp_ns < image.timestamp_ns) ++r;
    if (r < all_right.size() && all_right[r].timestamp_ns == image.timestamp_ns) {
      left_.push_back(image);
      right_.push_back(all_right[r]);
    }
  }
  if (left_.empty()) throw_input_error((mav0 / "cam1" / "data.csv").string(), 0, "timestamps shared with cam0", "none");

  const fs::path gt_path = mav0 / "state_groundtruth_estimate0" / "data.csv";
  for (const char* camera : {"cam0", "cam1"}) {
    for (const char* file : {"sensor.yaml", "data.csv", "data"}) source_paths_.push_back((mav0 / camera / file).string());
  }
  if (fs::exists(gt_path)) {
    source_paths_.push_back(gt_path.string());
    const auto body = read_euroc_ground_truth(gt_path.string());
    const Eigen::Isometry3d T_b_rect = cam0_.T_BS * rectifier_->T_raw_rect_left();
    // A gap of more than 4 samples at 200 Hz is a tracking dropout, not something to interpolate over.
    constexpr int64_t kMaxGapNs = 25'000'000;
    for (const auto& image : left_) {
      const auto T_w_b = interpolate_pose(body, image.timestamp_ns, kMaxGapNs);
      T_w_c_.push_back(T_w_b ? std::optional<Eigen::Isometry3d>(*T_w_b * T_b_rect) : std::nullopt);
    }
  }

  const fs::path dense = mav0 / "dense_ground_truth";
  if (fs::is_directory(dense)) {
    const std::string path = (dense / "rectified_camera.yaml").string();
    const DenseGroundTruthCamera written = read_dense_ground_truth_camera(path);
    check_same_rectification(written, size_, rectifier_->camera(), path);
    source_paths_.push_back(path);
    dense_dir_ = dense.string();
  }
}

StereoFrame EurocSequence::frame(size_t i) const {
  if (i >= size()) throw std::out_of_range("EurocSequence::frame: index " + std::to_string(i) + " of " + std::to_string(size()));
  StereoFrame out;
  const cv::Mat left = read_image(left_[i].path, ColorMode::kGray);
  const cv::Mat right = read_image(right_[i].path, ColorMode::kGray);
  for (const auto& [image, path] : {std::pair{&left, &left_[i].path}, std::pair{&right, &right_[i].path}}) {
    if (image->size() != size_) {
      throw_input_error(*path, 0, "the resolution of sensor.yaml " + std::to_string(size_.width) + "x" + std::to_string(size_.height),
                        std::to_string(image->cols) + "x" + std::to_string(image->rows));
    }
  }
  out.left = rectifier_->rectify_left(left);
  out.right = rectifier_->rectify_right(right);
  out.timestamp_ns = left_[i].timestamp_ns;
  return out;
}

DenseGroundTruth EurocSequence::dense_ground_truth(size_t i, unsigned fields) const {
  DenseGroundTruth gt;
  if (dense_dir_.empty()) return gt;
  if (i >= size()) throw std::out_of_range(name() + ": dense ground truth of frame " + std::to_string(i) + " of " + std::to_string(size()));
  const std::string stem = fs::path(left_[i].path).stem().string();
  auto load = [&](const char* sub, const char* ext, auto reader) {
    return read_field_if_present((fs::path(dense_dir_) / sub / (stem + ext)).string(), size_, reader);
  };
  if (fields & DenseGroundTruth::kDisparity) gt.disparity = load("disparity", ".png", read_disparity_png);
  if (fields & DenseGroundTruth::kFlowForward) gt.flow_fw = load("flow_fw", ".png", read_flow_png);
  if (fields & DenseGroundTruth::kFlowBackward) gt.flow_bw = load("flow_bw", ".png", read_flow_png);
  if (fields & DenseGroundTruth::kDepth) gt.depth = load("depth", ".npy", read_depth);
  return gt;
}

Eigen::Isometry3d EurocSequence::T_w_c(size_t i) const {
  if (!has_ground_truth(i)) throw std::out_of_range(name() + ": no ground-truth pose for frame " + std::to_string(i));
  return *T_w_c_[i];
}

}  // namespace sfvo::dataset
