#include "tools/bench/operator_count.h"

#include <ATen/record_function.h>

#include <set>
#include <stdexcept>
#include <vector>

namespace sfvo::bench {
namespace {

// Operators that only describe memory (views, metadata), allocate it or read one value back:
// leaves that launch no kernel on a GPU. `to` and `contiguous` that copy do so through copy_.
const std::set<std::string>& no_kernel_operators() {
  static const std::set<std::string> names{
      "aten::view", "aten::_reshape_alias", "aten::reshape", "aten::_unsafe_view", "aten::as_strided",
      "aten::expand", "aten::expand_as", "aten::view_as", "aten::permute", "aten::transpose", "aten::t",
      "aten::unsqueeze", "aten::squeeze", "aten::select", "aten::slice", "aten::narrow", "aten::unfold",
      "aten::diagonal", "aten::movedim", "aten::flatten", "aten::unflatten", "aten::split",
      "aten::split_with_sizes", "aten::chunk", "aten::unbind", "aten::view_as_real", "aten::alias",
      "aten::detach", "detach", "aten::lift_fresh", "aten::resolve_conj", "aten::resolve_neg",
      "aten::contiguous", "aten::to", "aten::empty", "aten::empty_strided", "aten::empty_like",
      "aten::resize_", "aten::set_", "aten::is_nonzero", "aten::item", "aten::_local_scalar_dense",
      "aten::size", "aten::stride", "aten::numel", "aten::dim", "aten::result_type"};
  return names;
}

struct Frame {
  const char* name;
  bool has_child = false;
  bool has_working_child = false;
};

struct CountState {
  OperatorCount count;
  std::vector<Frame> stack;
};

thread_local CountState* active = nullptr;

std::unique_ptr<at::ObserverContext> on_start(const at::RecordFunction& fn) {
  if (active == nullptr) return nullptr;
  if (!active->stack.empty()) active->stack.back().has_child = true;
  active->stack.push_back({fn.name(), false, false});
  ++active->count.dispatched;
  return nullptr;
}

void on_end(const at::RecordFunction&, at::ObserverContext*) {
  if (active == nullptr || active->stack.empty()) return;
  const Frame frame = active->stack.back();
  active->stack.pop_back();
  if (!frame.has_child) ++active->count.leaves;
  // A composite operator (convolution, matmul, linear) does its work through the operators it
  // calls; it is the innermost one with no working operator below it that launches the kernel.
  const bool works = frame.has_working_child || !no_kernel_operators().count(frame.name);
  if (works && !active->stack.empty()) active->stack.back().has_working_child = true;
  if (!works || frame.has_working_child) return;
  ++active->count.launching;
  ++active->count.launching_by_name[frame.name];
}

}  // namespace

int64_t launching_operators_so_far() { return active == nullptr ? 0 : active->count.launching; }

OperatorCount count_operators(const std::function<void()>& work) {
  if (active != nullptr) throw std::logic_error("count_operators: already counting on this thread");
  CountState state;
  active = &state;
  const auto handle =
      at::addThreadLocalCallback(at::RecordFunctionCallback(on_start, on_end).scopes({at::RecordScope::FUNCTION}));
  try {
    work();
  } catch (...) {
    at::removeCallback(handle);
    active = nullptr;
    throw;
  }
  at::removeCallback(handle);
  active = nullptr;
  return state.count;
}

}  // namespace sfvo::bench
