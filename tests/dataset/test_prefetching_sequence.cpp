#include "sfvo/core/error.h"
#include "sfvo/dataset/prefetching_sequence.h"

#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

using sfvo::dataset::PrefetchingSequence;
using sfvo::dataset::StereoFrame;

namespace {

// Frames made in memory (every pixel of frame i is i), counting the reads of each frame and the
// threads they ran on; frame `broken` throws an InputError naming its file.
class CountingSequence : public sfvo::dataset::StereoSequence {
 public:
  CountingSequence(size_t frames, size_t broken = static_cast<size_t>(-1), int read_ms = 0)
      : reads_(frames), broken_(broken), read_ms_(read_ms) {
    for (auto& r : reads_) r = 0;
  }
  std::string name() const override { return "counting"; }
  size_t size() const override { return reads_.size(); }
  StereoFrame frame(size_t i) const override {
    if (i >= reads_.size()) throw std::out_of_range("frame " + std::to_string(i));
    ++reads_[i];
    {
      std::lock_guard<std::mutex> lock(mutex_);
      threads_.push_back(std::this_thread::get_id());
    }
    if (read_ms_ > 0) std::this_thread::sleep_for(std::chrono::milliseconds(read_ms_));
    if (i == broken_) sfvo::throw_input_error("image_2/" + std::to_string(i) + ".png", "expected a PNG image");
    const auto value = static_cast<double>(i);
    return {cv::Mat(4, 6, CV_8UC1, cv::Scalar(value)), cv::Mat(4, 6, CV_8UC1, cv::Scalar(value + 100)),
            static_cast<int64_t>(i) * 1000};
  }
  sfvo::StereoCamera camera() const override { return {}; }
  cv::Size image_size() const override { return {6, 4}; }
  int64_t timestamp_ns(size_t i) const override { return static_cast<int64_t>(i) * 1000; }
  bool has_ground_truth(size_t) const override { return false; }
  Eigen::Isometry3d T_w_c(size_t) const override { throw std::out_of_range("no ground truth"); }

  int reads(size_t i) const { return reads_[i]; }
  std::vector<std::thread::id> threads() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return threads_;
  }

 private:
  mutable std::vector<std::atomic<int>> reads_;
  size_t broken_;
  int read_ms_;
  mutable std::mutex mutex_;
  mutable std::vector<std::thread::id> threads_;
};

int pixel(const cv::Mat& image) { return image.at<uint8_t>(0, 0); }

}  // namespace

TEST_CASE("a read-ahead sequence gives the wrapped frames and reads each once when read pair by pair",
          "[dataset][prefetch]") {
  CountingSequence sequence(6);
  PrefetchingSequence ahead(sequence);
  for (size_t i = 0; i + 1 < sequence.size(); ++i) {
    const StereoFrame a = ahead.frame(i), b = ahead.frame(i + 1);  // as the odometry reads a pair
    CHECK(pixel(a.left) == static_cast<int>(i));
    CHECK(pixel(a.right) == static_cast<int>(i) + 100);
    CHECK(pixel(b.left) == static_cast<int>(i) + 1);
    CHECK(b.timestamp_ns == static_cast<int64_t>(i + 1) * 1000);
  }
  for (size_t i = 0; i < sequence.size(); ++i) {
    CAPTURE(i);
    CHECK(sequence.reads(i) == 1);  // without the read-ahead: twice for every frame but the ends
  }
  CHECK(ahead.size() == 6);
  CHECK(ahead.name() == "counting");
}

TEST_CASE("a read-ahead sequence reads the next frame on another thread while the caller works",
          "[dataset][prefetch]") {
  CountingSequence sequence(4, static_cast<size_t>(-1), 150);
  PrefetchingSequence ahead(sequence);
  (void)ahead.frame(0);
  std::this_thread::sleep_for(std::chrono::milliseconds(400));  // the caller's work on frame 0
  CHECK(sequence.reads(1) == 1);  // read during that work, before it was asked for
  const auto started = std::chrono::steady_clock::now();
  CHECK(pixel(ahead.frame(1).left) == 1);
  const double waited_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
  CHECK(waited_ms < 100.0);  // a read takes 150 ms here; frame 1 was ready
  const auto threads = sequence.threads();
  REQUIRE(threads.size() >= 2);
  CHECK(threads[0] == std::this_thread::get_id());
  CHECK(threads[1] != std::this_thread::get_id());
}

TEST_CASE("a read-ahead sequence hands out its own copies of the images", "[dataset][prefetch]") {
  CountingSequence sequence(3);
  PrefetchingSequence ahead(sequence);
  StereoFrame first = ahead.frame(0);
  first.left.setTo(cv::Scalar(77));  // a caller drawing on its image
  CHECK(pixel(ahead.frame(0).left) == 0);
  CHECK(sequence.reads(0) == 1);
}

TEST_CASE("a frame that fails to read fails when it is asked for, naming its file, and not before",
          "[dataset][prefetch]") {
  CountingSequence sequence(4, /*broken=*/2);
  PrefetchingSequence ahead(sequence);
  CHECK(pixel(ahead.frame(0).left) == 0);
  CHECK_NOTHROW(ahead.frame(1));  // frame 2's read ahead has failed by now, unseen
  CHECK_THROWS_AS(ahead.frame(2), sfvo::InputError);
  try {
    (void)ahead.frame(2);
  } catch (const sfvo::InputError& e) {
    CHECK(std::string(e.what()).find("image_2/2.png") != std::string::npos);
  }
  CHECK(pixel(ahead.frame(3).left) == 3);  // and the sequence goes on after it
}

TEST_CASE("a read-ahead sequence reads no frame past the end, and random access works", "[dataset][prefetch]") {
  CountingSequence sequence(3);
  {
    PrefetchingSequence ahead(sequence);
    CHECK(pixel(ahead.frame(2).left) == 2);  // the last frame: nothing after it to read
    CHECK(pixel(ahead.frame(0).left) == 0);
    CHECK(pixel(ahead.frame(2).left) == 2);
    CHECK_THROWS_AS(ahead.frame(3), std::out_of_range);
  }
  CHECK(sequence.reads(2) == 1);
  CHECK(sequence.reads(1) == 1);  // read ahead after frame 0, never asked for
}
