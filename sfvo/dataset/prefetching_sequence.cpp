#include "sfvo/dataset/prefetching_sequence.h"

#include <system_error>

namespace sfvo::dataset {

PrefetchingSequence::PrefetchingSequence(const StereoSequence& sequence) : sequence_(sequence) {}

StereoFrame PrefetchingSequence::frame(size_t i) const {
  std::unique_lock<std::mutex> lock(mutex_);
  StereoFrame out;
  if (const auto kept = kept_.find(i); kept != kept_.end()) {
    out = kept->second;
  } else {
    std::future<StereoFrame> read;
    if (const auto pending = ahead_.find(i); pending != ahead_.end()) {
      read = std::move(pending->second);
      ahead_.erase(pending);
    }
    lock.unlock();
    out = read.valid() ? read.get() : sequence_.frame(i);  // rethrows the read's error, for this frame only
    lock.lock();
    kept_[i] = out;
    while (kept_.size() > 2) kept_.erase(kept_.begin()->first == i ? std::next(kept_.begin()) : kept_.begin());
  }
  const size_t next = i + 1;
  if (next < sequence_.size() && !kept_.count(next) && !ahead_.count(next)) {
    // One read ahead at a time: a caller that jumps about gets no more reads than it asks for.
    // Dropping a read under way waits for it (std::async's futures block when destroyed).
    ahead_.clear();
    try {
      ahead_[next] = std::async(std::launch::async, [this, next] { return sequence_.frame(next); });
    } catch (const std::system_error&) {
      ahead_.clear();  // no thread to read with: the next frame is read when it is asked for
    }
  }
  // The wrapped sequences hand out images of their own; so does this one, whatever a caller then
  // does to them in place.
  return {out.left.clone(), out.right.clone(), out.timestamp_ns};
}

}  // namespace sfvo::dataset
