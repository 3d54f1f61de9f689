#pragma once

#include <torch/torch.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace sfvo::training {

/// The rendezvous variables of a rank (as torchrun and tools/launch_distributed.sh set them).
struct DistributedEnv {
  int rank = 0;
  int world_size = 1;
  int local_rank = 0;  ///< rank on this host; picks cuda:<local_rank>
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;

  /// Reads RANK, WORLD_SIZE, LOCAL_RANK (default: RANK), MASTER_ADDR, MASTER_PORT. Without
  /// WORLD_SIZE (or with 1) the run is single-process. Throws InputError naming a variable that is
  /// set but malformed or out of range, or missing while WORLD_SIZE > 1.
  static DistributedEnv from_environment();
};

/// A c10d process group for data parallelism: TCPStore rendezvous, ProcessGroupNCCL for CUDA
/// tensors where the LibTorch build has NCCL, ProcessGroupGloo otherwise (CPU, or CUDA without NCCL).
class Distributed {
 public:
  /// Connects every rank (rank 0 hosts the TCPStore on master_port); blocks until all have joined
  /// or `timeout` passes. Throws InputError for a bad environment, c10::Error for network failure.
  static std::shared_ptr<Distributed> connect(const DistributedEnv& env, const torch::Device& device,
                                              std::chrono::milliseconds timeout = std::chrono::minutes(5));
  ~Distributed();
  /// Whether this build has c10d's Gloo backend (CPU ranks need it).
  static bool has_gloo();

  int rank() const { return rank_; }
  int world_size() const { return world_size_; }
  int local_rank() const { return local_rank_; }
  bool is_main() const { return rank_ == 0; }
  /// "gloo" or "nccl".
  const std::string& backend_name() const { return backend_name_; }

  /// Copies rank 0's parameters and buffers into every rank's module (before training, so that all
  /// ranks start equal whatever their initialisation).
  void broadcast_module(torch::nn::Module& module);
  /// Replaces each defined gradient by its mean over the ranks: gradients are flattened into buckets
  /// of about `bucket_bytes` (one dtype and device per bucket), all-reduced, divided by the world
  /// size and copied back. Every rank must pass the same parameters in the same order.
  void average_gradients(const std::vector<torch::Tensor>& parameters, int64_t bucket_bytes = 25LL << 20);
  /// Element-wise sum / max over the ranks, in place (a small CPU or device tensor).
  void all_reduce_sum(torch::Tensor& tensor);
  void all_reduce_max(torch::Tensor& tensor);
  void barrier();

 private:
  struct Impl;
  Distributed(std::unique_ptr<Impl> impl, const DistributedEnv& env, std::string backend_name);
  std::unique_ptr<Impl> impl_;
  int rank_;
  int world_size_;
  int local_rank_;
  std::string backend_name_;
};

/// The per-rank share of a global batch. Throws std::invalid_argument unless world_size divides it
/// (ranks must see equal shares for the mean of their gradients to be the combined batch's gradient).
int64_t local_batch_size(int64_t global_batch_size, int world_size);

/// The [begin, end) slice of `count` items that `rank` takes: contiguous, in rank order, sizes
/// differing by at most one.
std::pair<int64_t, int64_t> shard_range(int64_t count, int rank, int world_size);

}  // namespace sfvo::training
