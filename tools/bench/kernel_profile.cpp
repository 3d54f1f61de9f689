#include "tools/bench/kernel_profile.h"

#include <set>

#include "sfvo/core/error.h"
#include "sfvo/core/torch_compat.h"

#if SFVO_TORCH_AT_LEAST(2, 0) && !defined(SFVO_BENCH_NO_PROFILER)
#define SFVO_BENCH_HAS_PROFILER 1
#include <torch/csrc/autograd/profiler_kineto.h>
#else
#define SFVO_BENCH_HAS_PROFILER 0
#endif

namespace sfvo::bench {

bool kernel_profiler_available() { return SFVO_BENCH_HAS_PROFILER; }

void record_trace(const std::string& path, const torch::Device& device, const std::function<void()>& work) {
#if SFVO_BENCH_HAS_PROFILER
  using torch::profiler::impl::ActivityType;
  using torch::profiler::impl::ProfilerConfig;
  using torch::profiler::impl::ProfilerState;
  const ProfilerConfig config(ProfilerState::KINETO);
  std::set<ActivityType> activities{ActivityType::CPU};
  if (device.is_cuda()) activities.insert(ActivityType::CUDA);
  torch::autograd::profiler::prepareProfiler(config, activities);
  torch::autograd::profiler::enableProfiler(config, activities);
  try {
    work();
    if (device.is_cuda()) compat::cuda_synchronize(device);
  } catch (...) {
    torch::autograd::profiler::disableProfiler();
    throw;
  }
  torch::autograd::profiler::disableProfiler()->save(path);
#else
  (void)path;
  (void)device;
  (void)work;
  throw InputError("--profile needs LibTorch 2.x (its C++ profiler API) and SFVO_BENCH_PROFILER=ON, got " +
                   compat::torch_version());
#endif
}

}  // namespace sfvo::bench
