#pragma once

#include <torch/torch.h>

#include <functional>
#include <memory>
#include <vector>

namespace sfvo {

/// True where this build can capture CUDA graphs: a CUDA LibTorch, and SFVO_ENABLE_CUDA_GRAPHS on
/// (a visible GPU aside).
bool cuda_graphs_available();

/// A function of tensors on a CUDA device, captured once as a CUDA graph and replayed: each call
/// copies its inputs into the graph's own input tensors, replays the recorded kernels without
/// dispatching a single operator on the host, and returns clones of the graph's outputs (which the
/// next replay overwrites). A call whose input shapes, dtypes or defined-ness differ from the
/// captured ones captures again. `function` must be a pure function of its inputs that does not
/// synchronise with the host (no .item(), no data-dependent shapes, no host-to-device copies of
/// pageable memory); parameters it reads stay where they are, so a graph of a module sees later
/// changes of its weights in place. Capture runs `warmup_runs` calls first on a side stream, so
/// that cuDNN's autotuner, cuBLAS's workspaces and a TorchScript method's profiling runs are done.
class GraphedFunction {
 public:
  using Function = std::function<std::vector<torch::Tensor>(const std::vector<torch::Tensor>&)>;

  /// Throws std::invalid_argument for an empty function, a device that is not CUDA or
  /// warmup_runs < 1.
  GraphedFunction(Function function, const torch::Device& device, int warmup_runs = 3);
  ~GraphedFunction();
  GraphedFunction(GraphedFunction&&) noexcept;
  GraphedFunction& operator=(GraphedFunction&&) noexcept;

  /// Inputs may be empty or undefined (a function that reads buffers of its own). Throws
  /// std::invalid_argument when a defined input is not on the device, and std::runtime_error (with
  /// CUDA's reason) when the capture fails; the next call then tries to capture again.
  std::vector<torch::Tensor> operator()(const std::vector<torch::Tensor>& inputs);

  /// Captures so far (1 over a sequence of one size).
  int captures() const { return captures_; }

 private:
  struct Graph;
  void capture(const std::vector<torch::Tensor>& inputs);

  Function function_;
  torch::Device device_;
  int warmup_runs_;
  int captures_ = 0;
  std::unique_ptr<Graph> graph_;
};

}  // namespace sfvo
