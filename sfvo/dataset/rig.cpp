#include "sfvo/dataset/rig.h"

#include "sfvo/core/error.h"
#include "sfvo/dataset/text_parsing.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

namespace sfvo::dataset {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// Strict reading: unknown keys are errors listing the allowed ones, types are checked per key.
struct JsonReader {
  std::string path;

  void allow(const json& object, const std::string& where, const std::set<std::string>& keys) const {
    if (!object.is_object()) throw_input_error(path, 0, where + " to be an object", object.type_name());
    for (const auto& item : object.items()) {
      if (!keys.count(item.key())) {
        std::string allowed;
        for (const auto& k : keys) allowed += (allowed.empty() ? "" : ", ") + k;
        throw_input_error(path, 0, "a key of " + where + " among {" + allowed + "}", "'" + item.key() + "'");
      }
    }
  }
  double number(const json& object, const std::string& key, const std::string& where) const {
    if (!object.contains(key)) throw_input_error(path, 0, where + "." + key, "none");
    const json& v = object.at(key);
    if (!v.is_number() || !std::isfinite(v.get<double>())) throw_input_error(path, 0, where + "." + key + " a finite number", v.dump());
    return v.get<double>();
  }
  std::string text(const json& object, const std::string& key, const std::string& where) const {
    if (!object.contains(key)) throw_input_error(path, 0, where + "." + key, "none");
    const json& v = object.at(key);
    if (!v.is_string()) throw_input_error(path, 0, where + "." + key + " a string", v.dump());
    return v.get<std::string>();
  }
  std::vector<double> numbers(const json& object, const std::string& key, size_t count, const std::string& where) const {
    if (!object.contains(key)) throw_input_error(path, 0, where + "." + key, "none");
    const json& v = object.at(key);
    if (!v.is_array() || v.size() != count) {
      throw_input_error(path, 0, where + "." + key + " a list of " + std::to_string(count) + " numbers", v.dump());
    }
    std::vector<double> out;
    for (const auto& x : v) {
      if (!x.is_number() || !std::isfinite(x.get<double>())) throw_input_error(path, 0, where + "." + key + " finite numbers", x.dump());
      out.push_back(x.get<double>());
    }
    return out;
  }
};

RawCameraModel raw_camera(const JsonReader& r, const json& object, const std::string& where, cv::Size size) {
  r.allow(object, where, {"fx", "fy", "cx", "cy", "distortion"});
  RawCameraModel m;
  m.size = size;
  m.fx = r.number(object, "fx", where);
  m.fy = r.number(object, "fy", where);
  m.cx = r.number(object, "cx", where);
  m.cy = r.number(object, "cy", where);
  if (object.contains("distortion")) {
    const auto d = r.numbers(object, "distortion", 4, where);
    std::copy(d.begin(), d.end(), m.distortion.begin());
  }
  if (!(m.fx > 0.0 && m.fy > 0.0)) throw_input_error(r.path, 0, where + ".fx, fy > 0", std::to_string(m.fx));
  return m;
}

std::vector<std::string> list_folder(const fs::path& folder, const std::string& rig_path) {
  if (!fs::is_directory(folder)) throw_input_error(folder.string(), "image folder (named in " + rig_path + ") not found");
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(folder)) {
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    if (entry.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".pgm" || ext == ".ppm")) {
      files.push_back(entry.path().string());
    }
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw_input_error(folder.string(), "no images (png, jpg, pgm, ppm) in the folder");
  return files;
}

// "timestamp_s path" per line; '#' comments.
void read_list(const std::string& path, const fs::path& base, std::vector<int64_t>* times, std::vector<std::string>* files) {
  for (const auto& line : read_lines(path)) {
    if (trim(line.text)[0] == '#') continue;
    const auto fields = split(line.text, " \t,");
    if (fields.size() != 2) throw_input_error(path, line.number, "'timestamp_s path'", "'" + line.text + "'");
    const int64_t t = std::llround(parse_double(fields[0], path, line.number, "a timestamp in seconds") * 1e9);
    if (!times->empty() && t <= times->back()) {
      throw_input_error(path, line.number, "timestamps increasing after " + std::to_string(times->back()) + " ns",
                        std::to_string(t) + " ns");
    }
    const fs::path file = base / fields[1];
    if (!fs::is_regular_file(file)) throw_input_error(path, line.number, "an existing image", file.string() + " is missing");
    times->push_back(t);
    files->push_back(file.string());
  }
  if (files->empty()) throw_input_error(path, 0, "at least one image", "none");
}

}  // namespace

RigSequence::RigSequence(const std::string& rig_path, const std::string& root, const std::string& name) {
  std::ifstream in(rig_path);
  if (!in) throw_input_error(rig_path, "rig file not found");
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for a number beyond double
    throw_input_error(rig_path, 0, "valid JSON", e.what());
  }
  const JsonReader r{rig_path};
  r.allow(doc, "the rig", {"name", "width", "height", "color", "rectified", "raw", "left", "right", "timestamps",
                           "ground_truth", "ground_truth_max_gap_s"});
  const fs::path base = root.empty() ? fs::path(rig_path).parent_path() : fs::path(root);
  source_paths_.push_back(rig_path);
  name_ = !name.empty() ? name : (doc.contains("name") ? r.text(doc, "name", "the rig") : fs::path(rig_path).stem().string());
  size_ = cv::Size(static_cast<int>(r.number(doc, "width", "the rig")), static_cast<int>(r.number(doc, "height", "the rig")));
  if (size_.width < 1 || size_.height < 1) throw_input_error(rig_path, 0, "positive width and height", "non-positive");
  if (doc.contains("color")) {
    if (!doc["color"].is_boolean()) throw_input_error(rig_path, 0, "color a boolean", doc["color"].dump());
    mode_ = doc["color"].get<bool>() ? ColorMode::kColor : ColorMode::kGray;
  }
  if (doc.contains("rectified") == doc.contains("raw")) {
    throw_input_error(rig_path, 0, "exactly one of 'rectified' and 'raw'", doc.contains("raw") ? "both" : "neither");
  }
  if (doc.contains("rectified")) {
    const json& c = doc["rectified"];
    r.allow(c, "rectified", {"fx", "fy", "cx", "cy", "baseline_m"});
    camera_.fx = r.number(c, "fx", "rectified");
    camera_.fy = r.number(c, "fy", "rectified");
    camera_.cx = r.number(c, "cx", "rectified");
    camera_.cy = r.number(c, "cy", "rectified");
    camera_.baseline_m = r.number(c, "baseline_m", "rectified");
    try {
      camera_.validate();
    } catch (const std::invalid_argument& e) {
      throw_input_error(rig_path, std::string("rectified: ") + e.what());
    }
  } else {
    const json& c = doc["raw"];
    r.allow(c, "raw", {"left", "right", "T_left_right"});
    if (!c.contains("left") || !c.contains("right")) throw_input_error(rig_path, 0, "raw.left and raw.right", "a missing camera");
    const RawCameraModel left = raw_camera(r, c["left"], "raw.left", size_);
    const RawCameraModel right = raw_camera(r, c["right"], "raw.right", size_);
    const auto m = r.numbers(c, "T_left_right", 16, "raw");
    Eigen::Matrix4d M;
    for (int k = 0; k < 16; ++k) M(k / 4, k % 4) = m[static_cast<size_t>(k)];
    const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
    if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 || R.determinant() < 0.0) {
      throw_input_error(rig_path, 0, "raw.T_left_right a rigid transform (orthonormal rotation)", "another matrix");
    }
    Eigen::Isometry3d T_left_right = Eigen::Isometry3d::Identity();
    T_left_right.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
    T_left_right.translation() = M.topRightCorner<3, 1>();
    rectifier_ = std::make_unique<StereoRectifier>(left, right, T_left_right, rig_path);
    camera_ = rectifier_->camera();
  }

  // Images: {"folder": ...} or {"list": ...} per side.
  std::vector<int64_t> left_times, right_times;
  for (const bool right : {false, true}) {
    const std::string side = right ? "right" : "left";
    if (!doc.contains(side)) throw_input_error(rig_path, 0, "a key '" + side + "'", "none");
    const json& s = doc[side];
    r.allow(s, side, {"folder", "list"});
    auto& files = right ? right_ : left_;
    auto& times = right ? right_times : left_times;
    if (s.contains("list")) {
      source_paths_.push_back((base / r.text(s, "list", side)).string());
      read_list(source_paths_.back(), base, &times, &files);
      // A list may name images in any folder; each of them holds frames that a frame overlay
      // named by index could overwrite, as an image folder does.
      std::set<std::string> folders;
      for (const auto& file : files) folders.insert(fs::path(file).parent_path().string());
      source_paths_.insert(source_paths_.end(), folders.begin(), folders.end());
    } else {
      source_paths_.push_back((base / r.text(s, "folder", side)).string());
      files = list_folder(source_paths_.back(), rig_path);
    }
  }
  if (left_.size() != right_.size()) {
    throw_input_error(rig_path, 0, "as many right images as left ones (" + std::to_string(left_.size()) + ")",
                      std::to_string(right_.size()));
  }
  if (!left_times.empty()) {
    if (left_times != right_times) throw_input_error(rig_path, 0, "left and right lists with the same timestamps", "different ones");
    timestamps_ns_ = left_times;
  } else if (doc.contains("timestamps")) {
    const std::string path = (base / r.text(doc, "timestamps", "the rig")).string();
    source_paths_.push_back(path);
    for (const auto& line : read_lines(path)) {
      if (trim(line.text)[0] == '#') continue;
      const int64_t t = std::llround(parse_double(line.text, path, line.number, "a timestamp in seconds") * 1e9);
      if (!timestamps_ns_.empty() && t <= timestamps_ns_.back()) {
        throw_input_error(path, line.number, "timestamps increasing", std::to_string(t) + " ns after " +
                                                                          std::to_string(timestamps_ns_.back()));
      }
      timestamps_ns_.push_back(t);
    }
    if (timestamps_ns_.size() != left_.size()) {
      throw_input_error(path, 0, std::to_string(left_.size()) + " timestamps (one per image)", std::to_string(timestamps_ns_.size()));
    }
  } else {
    // Without a timestamps file the file names must be nanosecond timestamps (as in EuRoC).
    for (const auto& file : left_) {
      const std::string stem = fs::path(file).stem().string();
      timestamps_ns_.push_back(parse_int64(stem, file, 0, "a file name that is a timestamp in ns (or a 'timestamps' file)"));
    }
  }

  if (doc.contains("ground_truth")) {
    source_paths_.push_back((base / r.text(doc, "ground_truth", "the rig")).string());
    const auto poses = read_tum_trajectory(source_paths_.back());
    const double gap_s = doc.contains("ground_truth_max_gap_s") ? r.number(doc, "ground_truth_max_gap_s", "the rig") : 0.1;
    const Eigen::Isometry3d T_raw_rect = rectifier_ ? rectifier_->T_raw_rect_left() : Eigen::Isometry3d::Identity();
    for (const int64_t t : timestamps_ns_) {
      const auto T = interpolate_pose(poses, t, std::llround(gap_s * 1e9));
      T_w_c_.push_back(T ? std::optional<Eigen::Isometry3d>(*T * T_raw_rect) : std::nullopt);
    }
  }
}

StereoFrame RigSequence::frame(size_t i) const {
  if (i >= size()) throw std::out_of_range("RigSequence::frame: index " + std::to_string(i) + " of " + std::to_string(size()));
  StereoFrame out;
  cv::Mat images[2] = {read_image(left_[i], mode_), read_image(right_[i], mode_)};
  for (int s = 0; s < 2; ++s) {
    if (images[s].size() != size_) {
      throw_input_error(s == 0 ? left_[i] : right_[i], 0,
                        "the rig's image size " + std::to_string(size_.width) + "x" + std::to_string(size_.height),
                        std::to_string(images[s].cols) + "x" + std::to_string(images[s].rows));
    }
  }
  out.left = rectifier_ ? rectifier_->rectify_left(images[0]) : images[0];
  out.right = rectifier_ ? rectifier_->rectify_right(images[1]) : images[1];
  out.timestamp_ns = timestamps_ns_[i];
  return out;
}

Eigen::Isometry3d RigSequence::T_w_c(size_t i) const {
  if (!has_ground_truth(i)) throw std::out_of_range(name() + ": no ground-truth pose for frame " + std::to_string(i));
  return *T_w_c_[i];
}

}  // namespace sfvo::dataset
