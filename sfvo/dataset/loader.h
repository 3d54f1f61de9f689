#pragma once

#include "sfvo/dataset/samples.h"

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

namespace sfvo::dataset {

struct LoaderOptions {
  /// Samples per batch of this rank.
  int batch_size = 4;
  /// Data-parallel sharding: global batch k of an epoch is the world_size * batch_size samples
  /// order[k·world·b, (k+1)·world·b), and rank r takes the r-th batch_size of them, so the ranks'
  /// batches together are the batch one process with world·b samples would see. Needs drop_last
  /// when world_size > 1.
  int rank = 0;
  int world_size = 1;
  /// Worker threads that read, decode and assemble batches.
  int workers = 2;
  /// Batches prepared ahead of the consumer (the bound of the queue).
  int prefetch_batches = 4;
  bool shuffle = true;
  uint64_t seed = 0;
  bool drop_last = true;

  /// Throws std::invalid_argument naming each field that violates its rule.
  void validate() const;
};

/// A multi-threaded, prefetching batch loader. The order of samples is a pure function of (seed,
/// epoch), and so is every sample's augmentation, whatever the number of workers: batches are
/// produced in any order but handed out in sequence. Destruction stops and joins the workers.
class PrefetchLoader {
 public:
  PrefetchLoader(std::shared_ptr<const StereoPairDataset> dataset, LoaderOptions options);
  ~PrefetchLoader();
  PrefetchLoader(const PrefetchLoader&) = delete;
  PrefetchLoader& operator=(const PrefetchLoader&) = delete;

  /// Starts epoch `epoch` (stopping the current one): reshuffles with (seed, epoch). With
  /// first_batch > 0 (resuming mid-epoch) the epoch continues at that batch: the batches handed out
  /// are those an uninterrupted epoch hands out from there.
  void start_epoch(int64_t epoch, int64_t first_batch = 0);
  /// The next batch of the epoch, or nullopt at its end. Rethrows a worker's exception (e.g. an
  /// InputError naming a broken image) for the batch it happened in.
  std::optional<StereoPairBatch> next();
  /// Batches per epoch.
  size_t batches_per_epoch() const;
  /// Samples handed out per second of wall time since the epoch started.
  double samples_per_second() const;

 private:
  void stop_workers();
  void work();

  std::shared_ptr<const StereoPairDataset> dataset_;
  LoaderOptions options_;
  std::vector<size_t> order_;
  uint64_t epoch_seed_ = 0;
  size_t n_batches_ = 0;

  mutable std::mutex mutex_;
  std::condition_variable produced_;
  std::condition_variable consumed_;
  size_t next_to_make_ = 0;
  size_t next_to_hand_out_ = 0;
  bool stop_ = false;
  std::map<size_t, StereoPairBatch> ready_;
  std::map<size_t, std::exception_ptr> failed_;
  std::vector<std::thread> workers_;
  size_t samples_out_ = 0;
  std::chrono::steady_clock::time_point epoch_start_;
};

}  // namespace sfvo::dataset
