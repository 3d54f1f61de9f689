// c10d's process groups compile only under USE_C10D_GLOO / USE_C10D_NCCL. Debian's LibTorch flags
// carry USE_C10D_GLOO, PyTorch's bundled LibTorch carries neither: CMake sets SFVO_WITH_GLOO and
// SFVO_WITH_NCCL where it found the headers, and the macros follow them.
#if defined(SFVO_WITH_GLOO) && !defined(USE_C10D_GLOO)
#define USE_C10D_GLOO
#endif
#if defined(SFVO_WITH_NCCL) && !defined(USE_C10D_NCCL)
#define USE_C10D_NCCL
#endif

#include "sfvo/training/distributed.h"

#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#ifdef SFVO_WITH_GLOO
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#endif
#ifdef SFVO_WITH_NCCL
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif

#include <cstdlib>
#include <limits>
#include <optional>
#include <stdexcept>

#include "sfvo/core/environment.h"
#include "sfvo/core/error.h"

namespace sfvo::training {
namespace {

// Groups tensors into runs of one dtype and device of about `bucket_bytes`, in order.
std::vector<std::vector<torch::Tensor>> make_buckets(const std::vector<torch::Tensor>& tensors, int64_t bucket_bytes) {
  std::vector<std::vector<torch::Tensor>> buckets;
  int64_t bytes = 0;
  for (const auto& t : tensors) {
    const bool fits = !buckets.empty() && bytes < bucket_bytes && buckets.back().front().scalar_type() == t.scalar_type() &&
                      buckets.back().front().device() == t.device();
    if (!fits) {
      buckets.emplace_back();
      bytes = 0;
    }
    buckets.back().push_back(t);
    bytes += t.numel() * static_cast<int64_t>(t.element_size());
  }
  return buckets;
}

torch::Tensor flatten(const std::vector<torch::Tensor>& tensors) {
  std::vector<torch::Tensor> flat;
  flat.reserve(tensors.size());
  for (const auto& t : tensors) flat.push_back(t.reshape({-1}));
  return torch::cat(flat);  // [sum of numel]
}

void unflatten_into(const torch::Tensor& flat, const std::vector<torch::Tensor>& tensors) {
  int64_t offset = 0;
  for (const auto& t : tensors) {
    t.copy_(flat.narrow(0, offset, t.numel()).view_as(t));
    offset += t.numel();
  }
}

}  // namespace

bool Distributed::has_gloo() {
#ifdef SFVO_WITH_GLOO
  return true;
#else
  return false;
#endif
}

DistributedEnv DistributedEnv::from_environment() {
  DistributedEnv env;
  const auto world = environment_integer("WORLD_SIZE", 1, 65536);
  if (!world || *world == 1) return env;
  env.world_size = static_cast<int>(*world);
  const auto rank = environment_integer("RANK", 0, env.world_size - 1);
  if (!rank) throw_input_error("environment variable RANK", "expected the rank in [0, WORLD_SIZE), got none");
  env.rank = static_cast<int>(*rank);
  env.local_rank = static_cast<int>(environment_integer("LOCAL_RANK", 0, 65535).value_or(env.rank));
  const char* addr = std::getenv("MASTER_ADDR");
  if (addr == nullptr || *addr == '\0') throw_input_error("environment variable MASTER_ADDR", "expected rank 0's host, got none");
  env.master_addr = addr;
  const auto port = environment_integer("MASTER_PORT", 1, 65535);
  if (!port) throw_input_error("environment variable MASTER_PORT", "expected rank 0's TCP port, got none");
  env.master_port = static_cast<int>(*port);
  return env;
}

struct Distributed::Impl {
  c10::intrusive_ptr<c10d::TCPStore> store;
#ifdef SFVO_WITH_GLOO
  c10::intrusive_ptr<c10d::ProcessGroupGloo> gloo;
#endif
#ifdef SFVO_WITH_NCCL
  c10::intrusive_ptr<c10d::ProcessGroupNCCL> nccl;
#endif

  template <class F>
  void with_group(F&& f) {
#ifdef SFVO_WITH_NCCL
    if (nccl) return f(*nccl);
#endif
#ifdef SFVO_WITH_GLOO
    f(*gloo);
#endif
  }
};

Distributed::Distributed(std::unique_ptr<Impl> impl, const DistributedEnv& env, std::string backend_name)
    : impl_(std::move(impl)),
      rank_(env.rank),
      world_size_(env.world_size),
      local_rank_(env.local_rank),
      backend_name_(std::move(backend_name)) {}

Distributed::~Distributed() = default;

std::shared_ptr<Distributed> Distributed::connect(const DistributedEnv& env, const torch::Device& device,
                                                  std::chrono::milliseconds timeout) {
  if (env.world_size < 1 || env.rank < 0 || env.rank >= env.world_size) {
    throw_input_error("distributed environment", 0, "0 <= RANK < WORLD_SIZE",
                      "RANK " + std::to_string(env.rank) + ", WORLD_SIZE " + std::to_string(env.world_size));
  }
  auto impl = std::make_unique<Impl>();
  c10d::TCPStoreOptions store_options;
  store_options.port = static_cast<std::uint16_t>(env.master_port);
  store_options.isServer = env.rank == 0;
  store_options.numWorkers = static_cast<size_t>(env.world_size);
  store_options.waitWorkers = true;
  store_options.timeout = timeout;
  impl->store = c10::make_intrusive<c10d::TCPStore>(env.master_addr, store_options);
  std::string backend;
#ifdef SFVO_WITH_NCCL
  if (device.is_cuda()) {
    auto options = c10d::ProcessGroupNCCL::Options::create();
    options->timeout = timeout;
    impl->nccl = c10::make_intrusive<c10d::ProcessGroupNCCL>(impl->store, env.rank, env.world_size, options);
    backend = "nccl";
  }
#endif
  if (backend.empty()) {
#ifdef SFVO_WITH_GLOO
    auto options = c10d::ProcessGroupGloo::Options::create(timeout);
    // Gloo binds to the interface that reaches MASTER_ADDR's name; loopback for a single host.
    const bool local = env.master_addr == "127.0.0.1" || env.master_addr == "localhost";
    options->devices.push_back(local ? c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1")
                                     : c10d::ProcessGroupGloo::createDefaultDevice());
    impl->gloo = c10::make_intrusive<c10d::ProcessGroupGloo>(impl->store, env.rank, env.world_size, options);
    backend = "gloo";
#else
    throw std::invalid_argument(std::string("distributed training on ") + (device.is_cuda() ? "CUDA" : "the CPU") +
                                " needs " + (device.is_cuda() ? "NCCL or Gloo" : "Gloo") +
                                ", and this build has neither (see docs/training.md, build notes)");
#endif
  }
  return std::shared_ptr<Distributed>(new Distributed(std::move(impl), env, backend));
}

void Distributed::broadcast_module(torch::nn::Module& module) {
  std::vector<torch::Tensor> tensors;
  for (const auto& p : module.parameters(true)) tensors.push_back(p.detach());
  for (const auto& b : module.buffers(true)) tensors.push_back(b.detach());
  torch::NoGradGuard no_grad;
  for (const auto& bucket : make_buckets(tensors, 25LL << 20)) {
    std::vector<torch::Tensor> flat = {flatten(bucket)};
    impl_->with_group([&](auto& group) { group.broadcast(flat, c10d::BroadcastOptions{})->wait(); });
    unflatten_into(flat[0], bucket);
  }
}

void Distributed::average_gradients(const std::vector<torch::Tensor>& parameters, int64_t bucket_bytes) {
  if (world_size_ == 1) return;
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> grads;
  for (auto p : parameters) {
    // A parameter unused on this rank still takes part, so every rank's buckets line up.
    if (!p.grad().defined()) p.mutable_grad() = torch::zeros_like(p);
    grads.push_back(p.grad());
  }
  for (const auto& bucket : make_buckets(grads, bucket_bytes)) {
    std::vector<torch::Tensor> flat = {flatten(bucket)};
    impl_->with_group([&](auto& group) { group.allreduce(flat, c10d::AllreduceOptions{})->wait(); });
    flat[0].div_(world_size_);
    unflatten_into(flat[0], bucket);
  }
}

void Distributed::all_reduce_sum(torch::Tensor& tensor) {
  std::vector<torch::Tensor> list = {tensor};
  impl_->with_group([&](auto& group) { group.allreduce(list, c10d::AllreduceOptions{})->wait(); });
}

void Distributed::all_reduce_max(torch::Tensor& tensor) {
  std::vector<torch::Tensor> list = {tensor};
  c10d::AllreduceOptions options;
  options.reduceOp = c10d::ReduceOp::MAX;
  impl_->with_group([&](auto& group) { group.allreduce(list, options)->wait(); });
}

void Distributed::barrier() {
  impl_->with_group([&](auto& group) { group.barrier(c10d::BarrierOptions{})->wait(); });
}

int64_t local_batch_size(int64_t global_batch_size, int world_size) {
  if (world_size < 1 || global_batch_size % world_size != 0) {
    throw std::invalid_argument("training.batch_size = " + std::to_string(global_batch_size) +
                                " violates divisible by the number of ranks (" + std::to_string(world_size) + ")");
  }
  return global_batch_size / world_size;
}

std::pair<int64_t, int64_t> shard_range(int64_t count, int rank, int world_size) {
  TORCH_CHECK(world_size > 0 && rank >= 0 && rank < world_size, "shard_range: expected 0 <= rank < world_size, got rank ",
              rank, " of ", world_size);
  const int64_t base = count / world_size, extra = count % world_size;
  const int64_t begin = rank * base + std::min<int64_t>(rank, extra);
  return {begin, begin + base + (rank < extra ? 1 : 0)};
}

}  // namespace sfvo::training
