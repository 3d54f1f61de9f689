#pragma once

#include <future>
#include <map>
#include <mutex>

#include "sfvo/dataset/stereo_sequence.h"

namespace sfvo::dataset {

/// A sequence read ahead: frame(i) returns frame i of the wrapped sequence and starts reading
/// frame i + 1 on another thread, and the last two frames read are kept. The odometry reads frames
/// (i, i + 1) for every pair, so each frame is decoded once, while the network works on the pair
/// before it. On a GPU, reading and decoding the PNGs was 30 of sfvo_infer's 44 ms per frame (H100,
/// session 23). Everything else is the wrapped sequence's. The wrapped sequence must outlive this one.
class PrefetchingSequence final : public StereoSequence {
 public:
  explicit PrefetchingSequence(const StereoSequence& sequence);
  PrefetchingSequence(const PrefetchingSequence&) = delete;
  PrefetchingSequence& operator=(const PrefetchingSequence&) = delete;

  std::string name() const override { return sequence_.name(); }
  size_t size() const override { return sequence_.size(); }
  /// Throws what the wrapped sequence throws for frame i (a read ahead that failed throws only
  /// when its frame is asked for).
  StereoFrame frame(size_t i) const override;
  StereoCamera camera() const override { return sequence_.camera(); }
  cv::Size image_size() const override { return sequence_.image_size(); }
  int64_t timestamp_ns(size_t i) const override { return sequence_.timestamp_ns(i); }
  bool has_ground_truth(size_t i) const override { return sequence_.has_ground_truth(i); }
  Eigen::Isometry3d T_w_c(size_t i) const override { return sequence_.T_w_c(i); }
  std::vector<std::string> source_paths() const override { return sequence_.source_paths(); }
  DenseGroundTruth dense_ground_truth(size_t i, unsigned fields) const override {
    return sequence_.dense_ground_truth(i, fields);
  }

 private:
  const StereoSequence& sequence_;
  mutable std::mutex mutex_;
  mutable std::map<size_t, StereoFrame> kept_;                 // at most the last two frames read
  // At most one read under way. Declared last, so destroyed first: its future waits for the read,
  // which uses sequence_.
  mutable std::map<size_t, std::future<StereoFrame>> ahead_;
};

}  // namespace sfvo::dataset
