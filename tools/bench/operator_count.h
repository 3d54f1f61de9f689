#pragma once

// How many LibTorch operators a piece of work dispatches, for `sfvo_bench e2e --count-ops`. On a GPU
// whose frame is bound by the host's dispatch (session 11: bf16 GPU work 12.2 ms of a 27.5 ms
// frame, 1438 kernels), the number of operators that launch kernels is the frame's cost, and it
// can be counted on any device.

#include <cstdint>
#include <functional>
#include <map>
#include <string>

namespace sfvo::bench {

struct OperatorCount {
  int64_t dispatched = 0;  ///< every operator call, nested ones included
  int64_t leaves = 0;      ///< calls that dispatched no other operator: the ones that do the work
  int64_t launching = 0;   ///< innermost calls that do work (below them only views and allocations):
                           ///< about one kernel each on a GPU
  std::map<std::string, int64_t> launching_by_name;
};

/// Launching operators counted so far by the count_operators call running on this thread (0 outside
/// one): for splitting a count by the stages of the work.
int64_t launching_operators_so_far();

/// Runs `work` on this thread and counts the operators it dispatches (RecordFunction callbacks,
/// present in LibTorch 1.13 and 2.x). Not reentrant: one count at a time per thread.
OperatorCount count_operators(const std::function<void()>& work);

}  // namespace sfvo::bench
