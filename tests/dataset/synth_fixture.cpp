#include "tests/dataset/synth_fixture.h"

#include "tests/support.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>

namespace sfvo::test {
namespace {

// The rendered sequences live until the test process ends, then their folders are removed.
struct Cache {
  std::map<std::string, TinySequence> sequences;
  ~Cache() {
    for (const auto& entry : sequences) {
      std::error_code ec;
      std::filesystem::remove_all(entry.second.root, ec);
    }
  }
};

const TinySequence& cached(const std::string& key, const dataset::synthetic::SynthOptions& options) {
  static std::mutex mutex;
  static Cache cache_holder;
  auto& cache = cache_holder.sequences;
  std::lock_guard<std::mutex> lock(mutex);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  TinySequence seq;
  seq.options = options;
  seq.options.out_dir = make_temp_dir("sfvo_" + key);
  seq.root = seq.options.out_dir;
  seq.result = dataset::synthetic::generate_sequence(seq.options);
  return cache.emplace(key, std::move(seq)).first->second;
}

}  // namespace

const TinySequence& tiny_kitti(bool dynamic) {
  dataset::synthetic::SynthOptions options;
  options.layout = "kitti";
  options.frames = 6;
  options.seed = 7;
  options.width = 160;
  options.height = 96;
  options.dynamic_objects = dynamic ? 3 : 0;
  options.threads = 2;
  return cached(dynamic ? "kitti_dynamic" : "kitti_static", options);
}

const TinySequence& tiny_euroc(bool dynamic) {
  dataset::synthetic::SynthOptions options;
  options.layout = "euroc";
  options.frames = 8;
  options.seed = 5;
  options.width = 188;
  options.height = 120;
  options.dynamic_objects = dynamic ? 2 : 0;
  options.threads = 2;
  return cached(dynamic ? "euroc_dynamic" : "euroc", options);
}

FlowCheck check_ground_truth_flow(const dataset::StereoSequence& seq, size_t i, bool forward) {
  const auto gt = seq.dense_ground_truth(i);
  REQUIRE(gt.depth);
  const auto& flow = forward ? gt.flow_fw : gt.flow_bw;
  REQUIRE(flow);
  const size_t j = forward ? i + 1 : i - 1;
  const Eigen::Isometry3d T_next_cur = seq.T_w_c(j).inverse() * seq.T_w_c(i);
  const StereoCamera cam = seq.camera();
  FlowCheck out;
  for (int y = 0; y < flow->values.rows; ++y) {
    for (int x = 0; x < flow->values.cols; ++x) {
      ++out.total;
      if (!flow->valid.at<uint8_t>(y, x)) continue;
      ++out.valid;
      const double z = gt.depth->values.at<float>(y, x);
      const Eigen::Vector3d Xn = T_next_cur * Eigen::Vector3d(z * (x - cam.cx) / cam.fx, z * (y - cam.cy) / cam.fy, z);
      const double du = cam.fx * Xn.x() / Xn.z() + cam.cx - x, dv = cam.fy * Xn.y() / Xn.z() + cam.cy - y;
      const cv::Vec2f stored = flow->values.at<cv::Vec2f>(y, x);
      const double error = std::hypot(stored[0] - du, stored[1] - dv);
      if (error > 1.0) {
        ++out.moving;
      } else {
        out.max_error = std::max(out.max_error, error);
      }
    }
  }
  return out;
}

DisparityCheck check_ground_truth_disparity(const dataset::StereoSequence& seq, size_t i) {
  const auto gt = seq.dense_ground_truth(i);
  REQUIRE(gt.disparity);
  REQUIRE(gt.depth);
  const double fxb = seq.camera().fx * seq.camera().baseline_m;
  DisparityCheck out;
  for (int y = 0; y < gt.depth->values.rows; ++y) {
    for (int x = 0; x < gt.depth->values.cols; ++x) {
      ++out.total;
      if (!gt.disparity->valid.at<uint8_t>(y, x)) continue;
      ++out.valid;
      const double expected = fxb / gt.depth->values.at<float>(y, x);
      out.max_error = std::max(out.max_error, std::abs(gt.disparity->values.at<float>(y, x) - expected));
    }
  }
  return out;
}

}  // namespace sfvo::test
