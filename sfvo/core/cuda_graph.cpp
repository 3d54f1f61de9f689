#include "sfvo/core/cuda_graph.h"

#include <stdexcept>
#include <string>

#ifdef SFVO_CUDA_GRAPHS
#include <ATen/cuda/CUDAGraph.h>
#include <c10/cuda/CUDAFunctions.h>
#include <c10/cuda/CUDAGuard.h>
#include <c10/cuda/CUDAStream.h>
#include <cuda_runtime_api.h>

#include "sfvo/core/torch_compat.h"
#endif

namespace sfvo {

namespace {

void check_inputs(const std::vector<torch::Tensor>& inputs, const torch::Device& device) {
  for (size_t i = 0; i < inputs.size(); ++i) {
    const bool elsewhere = inputs[i].defined() && (inputs[i].device().type() != device.type() ||
                                                   (device.has_index() && inputs[i].device().index() != device.index()));
    if (elsewhere) {
      throw std::invalid_argument("GraphedFunction: expected input " + std::to_string(i) + " on " + device.str() +
                                  ", got " + inputs[i].device().str());
    }
  }
}

}  // namespace

#ifdef SFVO_CUDA_GRAPHS

namespace {

// What a capture depends on: per input, defined-ness, dtype and sizes (device checked separately).
bool same_signature(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].defined() != b[i].defined()) return false;
    if (a[i].defined() && (a[i].scalar_type() != b[i].scalar_type() || a[i].sizes() != b[i].sizes())) return false;
  }
  return true;
}

}  // namespace

bool cuda_graphs_available() { return true; }

struct GraphedFunction::Graph {
  std::vector<torch::Tensor> inputs, outputs;
  at::cuda::CUDAGraph graph;
};

void GraphedFunction::capture(const std::vector<torch::Tensor>& inputs) {
  const auto device = device_;
  graph_.reset();
  auto graph = std::make_unique<Graph>();
  for (const auto& x : inputs) graph->inputs.push_back(x.defined() ? x.clone() : x);
  // Capture wants a stream other than the legacy default one, and the warm-up runs there too, so
  // that the allocator's blocks the capture reuses belong to that stream. Host synchronisations
  // around it (once per signature) order it after the clones above and the replays after it.
  auto side = c10::cuda::getStreamFromPool(/*isHighPriority=*/false, device.index());
  auto current = c10::cuda::getCurrentCUDAStream(device.index());
  current.synchronize();
  {
    c10::cuda::CUDAStreamGuard guard(side);
    for (int i = 0; i < warmup_runs_; ++i) function_(graph->inputs);
    const auto pool = compat::new_capture_pool();
    try {
      graph->graph.capture_begin(pool);
      graph->outputs = function_(graph->inputs);
      graph->graph.capture_end();
    } catch (const std::exception& e) {
      // Leave the stream's capture mode and clear CUDA's sticky error, so the caller can go on
      // without the graph.
      cudaGraph_t abandoned = nullptr;
      cudaStreamEndCapture(side.stream(), &abandoned);
      if (abandoned != nullptr) cudaGraphDestroy(abandoned);
      cudaGetLastError();
      compat::abandon_capture_pool(device.has_index() ? device.index() : c10::cuda::current_device(), pool);
      // The aborted capture also left the CUDA generator expecting its end: every random draw after
      // it failed ("Offset increment outside graph capture", LibTorch 2.11, H100, session 23). A
      // capture of one trivial kernel, begun and ended, closes that state through the public API.
      try {
        auto scratch = torch::zeros({1}, torch::TensorOptions().device(device));
        at::cuda::CUDAGraph repair;
        repair.capture_begin();
        scratch.add_(1);
        repair.capture_end();
      } catch (const std::exception&) {
        cudaGetLastError();
      }
      const std::string what = e.what();
      throw std::runtime_error("GraphedFunction: CUDA graph capture failed: " + what.substr(0, what.find('\n')));
    }
  }
  side.synchronize();
  graph_ = std::move(graph);
  ++captures_;
}

std::vector<torch::Tensor> GraphedFunction::operator()(const std::vector<torch::Tensor>& inputs) {
  if (!device_.has_index()) device_ = torch::Device(torch::kCUDA, c10::cuda::current_device());
  check_inputs(inputs, device_);
  if (!graph_ || !same_signature(inputs, graph_->inputs)) capture(inputs);
  for (size_t i = 0; i < inputs.size(); ++i) {
    if (inputs[i].defined()) graph_->inputs[i].copy_(inputs[i]);
  }
  c10::cuda::CUDAGuard guard(device_);
  graph_->graph.replay();
  std::vector<torch::Tensor> outputs;
  outputs.reserve(graph_->outputs.size());
  for (const auto& y : graph_->outputs) outputs.push_back(y.defined() ? y.clone() : y);
  return outputs;
}

#else

bool cuda_graphs_available() { return false; }

struct GraphedFunction::Graph {};

void GraphedFunction::capture(const std::vector<torch::Tensor>&) {
  throw std::runtime_error(
      "GraphedFunction: this build captures no CUDA graphs (a CPU LibTorch, or SFVO_ENABLE_CUDA_GRAPHS=OFF)");
}

std::vector<torch::Tensor> GraphedFunction::operator()(const std::vector<torch::Tensor>& inputs) {
  check_inputs(inputs, device_);
  capture(inputs);
  return {};
}

#endif

GraphedFunction::GraphedFunction(Function function, const torch::Device& device, int warmup_runs)
    : function_(std::move(function)), device_(device), warmup_runs_(warmup_runs) {
  if (!function_) throw std::invalid_argument("GraphedFunction: expected a function, got an empty one");
  if (!device_.is_cuda()) throw std::invalid_argument("GraphedFunction: expected a CUDA device, got " + device_.str());
  if (warmup_runs_ < 1) {
    throw std::invalid_argument("GraphedFunction: expected warmup_runs >= 1, got " + std::to_string(warmup_runs_));
  }
}

GraphedFunction::~GraphedFunction() = default;
GraphedFunction::GraphedFunction(GraphedFunction&&) noexcept = default;
GraphedFunction& GraphedFunction::operator=(GraphedFunction&&) noexcept = default;

}  // namespace sfvo
