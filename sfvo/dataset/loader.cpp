#include "sfvo/dataset/loader.h"

#include <algorithm>
#include <numeric>
#include <random>
#include <stdexcept>

namespace sfvo::dataset {

void LoaderOptions::validate() const {
  std::string problems;
  auto check = [&](bool ok, const std::string& message) {
    if (!ok) problems += (problems.empty() ? "" : "; ") + message;
  };
  check(batch_size >= 1, "batch_size = " + std::to_string(batch_size) + " violates >= 1");
  check(workers >= 1 && workers <= 256, "workers = " + std::to_string(workers) + " violates 1 <= workers <= 256");
  check(world_size >= 1, "world_size = " + std::to_string(world_size) + " violates >= 1");
  check(rank >= 0 && rank < world_size, "rank = " + std::to_string(rank) + " violates 0 <= rank < world_size");
  check(drop_last || world_size == 1, "drop_last = false violates world_size == 1 (ranks need equal batches)");
  check(prefetch_batches >= 1, "prefetch_batches = " + std::to_string(prefetch_batches) + " violates >= 1");
  if (!problems.empty()) throw std::invalid_argument("LoaderOptions: " + problems);
}

PrefetchLoader::PrefetchLoader(std::shared_ptr<const StereoPairDataset> dataset, LoaderOptions options)
    : dataset_(std::move(dataset)), options_(options) {
  options_.validate();
  if (dataset_->size() == 0) throw std::invalid_argument("PrefetchLoader: the dataset has no sample pairs");
  start_epoch(0);
}

PrefetchLoader::~PrefetchLoader() { stop_workers(); }

void PrefetchLoader::stop_workers() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  produced_.notify_all();
  consumed_.notify_all();
  for (auto& t : workers_) t.join();
  workers_.clear();
}

size_t PrefetchLoader::batches_per_epoch() const { return n_batches_; }

void PrefetchLoader::start_epoch(int64_t epoch, int64_t first_batch) {
  stop_workers();
  order_.resize(dataset_->size());
  std::iota(order_.begin(), order_.end(), size_t{0});
  epoch_seed_ = options_.seed * 1000003u + static_cast<uint64_t>(epoch);
  if (options_.shuffle) {
    std::mt19937_64 rng(epoch_seed_);
    std::shuffle(order_.begin(), order_.end(), rng);
  }
  const size_t global = static_cast<size_t>(options_.batch_size) * static_cast<size_t>(options_.world_size);
  n_batches_ = options_.drop_last ? order_.size() / global : (order_.size() + global - 1) / global;
  if (first_batch < 0 || static_cast<size_t>(first_batch) > n_batches_) {
    throw std::invalid_argument("PrefetchLoader: first_batch = " + std::to_string(first_batch) +
                                " violates 0 <= first_batch <= " + std::to_string(n_batches_));
  }
  stop_ = false;
  next_to_make_ = static_cast<size_t>(first_batch);
  next_to_hand_out_ = static_cast<size_t>(first_batch);
  ready_.clear();
  failed_.clear();
  samples_out_ = 0;
  epoch_start_ = std::chrono::steady_clock::now();
  for (int w = 0; w < options_.workers; ++w) workers_.emplace_back([this]() { work(); });
}

void PrefetchLoader::work() {
  for (;;) {
    size_t batch_index = 0;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      consumed_.wait(lock, [&]() {
        return stop_ || next_to_make_ >= n_batches_ ||
               next_to_make_ < next_to_hand_out_ + static_cast<size_t>(options_.prefetch_batches);
      });
      if (stop_ || next_to_make_ >= n_batches_) return;
      batch_index = next_to_make_++;
    }
    try {
      const size_t b = static_cast<size_t>(options_.batch_size);
      const size_t first = (batch_index * static_cast<size_t>(options_.world_size) + static_cast<size_t>(options_.rank)) * b;
      const size_t last = std::min(first + b, order_.size());
      std::vector<StereoPairSample> samples;
      for (size_t k = first; k < last; ++k) samples.push_back(dataset_->get(order_[k], epoch_seed_));
      StereoPairBatch batch = collate(samples);
      std::lock_guard<std::mutex> lock(mutex_);
      ready_.emplace(batch_index, std::move(batch));
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      failed_.emplace(batch_index, std::current_exception());
    }
    produced_.notify_all();
  }
}

std::optional<StereoPairBatch> PrefetchLoader::next() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (next_to_hand_out_ >= n_batches_) return std::nullopt;
  const size_t wanted = next_to_hand_out_;
  produced_.wait(lock, [&]() { return ready_.count(wanted) > 0 || failed_.count(wanted) > 0; });
  ++next_to_hand_out_;
  consumed_.notify_all();
  if (auto it = failed_.find(wanted); it != failed_.end()) {
    std::exception_ptr error = it->second;
    failed_.erase(it);
    std::rethrow_exception(error);
  }
  StereoPairBatch batch = std::move(ready_.at(wanted));
  ready_.erase(wanted);
  samples_out_ += static_cast<size_t>(batch.size());
  return batch;
}

double PrefetchLoader::samples_per_second() const {
  std::lock_guard<std::mutex> lock(mutex_);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_start_).count();
  return s > 0.0 ? static_cast<double>(samples_out_) / s : 0.0;
}

}  // namespace sfvo::dataset
