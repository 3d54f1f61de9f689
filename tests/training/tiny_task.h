#pragma once

// A small regression task for the trainer tests: an MLP with dropout (so that resuming must restore
// the RNG) fitting y = x . w + noise on a data stream that is a pure function of (seed, epoch, batch).

#include <torch/torch.h>

#include <csignal>
#include <functional>
#include <limits>
#include <optional>
#include <set>

#include "sfvo/training/stop_signal.h"
#include "sfvo/training/trainable_model.h"

namespace sfvo::test {

struct TinyBatch {
  torch::Tensor x;  // [B, 4]
  torch::Tensor y;  // [B, 1]
  bool poison = false;
};

struct TinyNetImpl : torch::nn::Module {
  explicit TinyNetImpl(double dropout = 0.1)
      : fc1(register_module("fc1", torch::nn::Linear(4, 16))),
        drop(register_module("drop", torch::nn::Dropout(dropout))),
        fc2(register_module("fc2", torch::nn::Linear(16, 1))) {
    register_buffer("calls", torch::zeros({1}, torch::kLong));
  }
  torch::Tensor forward(const torch::Tensor& x) { return fc2(drop(torch::tanh(fc1(x)))); }
  torch::nn::Linear fc1;
  torch::nn::Dropout drop;
  torch::nn::Linear fc2;
};
TORCH_MODULE(TinyNet);

class TinyModel : public training::TrainableModel<TinyBatch> {
 public:
  explicit TinyModel(double dropout = 0.1) : net(dropout) {}
  torch::nn::Module& module() override { return *net; }
  loss::LossTerms training_step(const TinyBatch& batch) override {
    const torch::Tensor prediction = net->forward(batch.x);  // [B, 1]
    loss::LossTerms terms;
    torch::Tensor mse = (prediction - batch.y).pow(2).mean();
    if (batch.poison) mse = mse * std::numeric_limits<float>::quiet_NaN();
    terms.add("mse", mse);
    terms.add("l1_weights", 1e-3 * net->fc1->weight.abs().mean());
    return terms;
  }
  std::vector<std::string> freeze_prefixes(training::FreezeGroup group) const override {
    if (group == training::FreezeGroup::kBackbone) return {"fc1."};
    if (group == training::FreezeGroup::kHead) return {"fc2."};
    return {};
  }
  TinyNet net;
};

class TinyStream : public training::BatchStream<TinyBatch> {
 public:
  /// `global_batch` samples per step, of which this stream hands out rank's contiguous share.
  TinyStream(int64_t batches, int64_t global_batch, int64_t seed, int rank = 0, int world = 1)
      : batches_(batches), global_batch_(global_batch), seed_(seed), rank_(rank), world_(world) {}
  int64_t batches_per_epoch() const override { return batches_; }
  void start_epoch(int64_t epoch, int64_t first_batch) override {
    epoch_ = epoch;
    batch_ = first_batch;
  }
  std::optional<TinyBatch> next() override {
    if (batch_ >= batches_) return std::nullopt;
    const int64_t iteration = epoch_ * batches_ + batch_;
    if (on_next) on_next(iteration);
    auto generator = at::detail::createCPUGenerator(static_cast<uint64_t>(seed_ * 1000003 + epoch_ * 1009 + batch_));
    const torch::Tensor x = torch::randn({global_batch_, 4}, generator);  // [B, 4]
    const torch::Tensor w = torch::tensor({0.5f, -1.0f, 2.0f, 0.25f}).view({4, 1});
    const torch::Tensor y = x.matmul(w) + 0.05 * torch::randn({global_batch_, 1}, generator);  // [B, 1]
    const int64_t share = global_batch_ / world_;
    TinyBatch batch{x.narrow(0, rank_ * share, share), y.narrow(0, rank_ * share, share),
                    poison_iterations.count(iteration) > 0};
    ++batch_;
    if (sigint_at_iteration == iteration) std::raise(SIGINT);
    if (stop_at_iteration == iteration) training::request_stop();
    return batch;
  }
  int64_t batch_size(const TinyBatch& batch) const override { return batch.x.size(0); }

  std::set<int64_t> poison_iterations;  ///< these iterations' loss is NaN
  int64_t sigint_at_iteration = -1;     ///< raise SIGINT while handing out this iteration's batch
  int64_t stop_at_iteration = -1;       ///< request_stop() likewise
  std::function<void(int64_t)> on_next;  ///< called with the iteration before its batch is made

 private:
  int64_t batches_, global_batch_, seed_;
  int rank_, world_;
  int64_t epoch_ = 0, batch_ = 0;
};

}  // namespace sfvo::test
