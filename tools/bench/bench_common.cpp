#include <cstdio>
#include <sstream>

#ifdef SFVO_BENCH_CUDA_STATS
#include <c10/cuda/CUDACachingAllocator.h>
#endif

#include "sfvo/core/error.h"
#include "tools/bench/benchmarks.h"

namespace sfvo::bench {

bool printed_help(cxxopts::Options& options, const cxxopts::ParseResult& args) {
  if (!args.count("help")) return false;
  std::printf("%s\n", options.help().c_str());
  return true;
}

std::vector<Size> parse_sizes(const std::string& text) {
  std::vector<Size> sizes;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    Size size{};
    char x = 0;
    std::stringstream parse(item);
    if (!(parse >> size.height >> x >> size.width) || x != 'x' || size.height <= 0 || size.width <= 0) {
      throw InputError("expected --sizes as HxW[,HxW...], got '" + text + "'");
    }
    sizes.push_back(size);
  }
  return sizes;
}

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) items.push_back(item);
  return items;
}

void reset_peak_memory(const torch::Device& device) {
#ifdef SFVO_BENCH_CUDA_STATS
  if (device.is_cuda()) {
    // Cached blocks of earlier rows (a graph's pool among them) would count in this row's
    // reservation; what live tensors and graphs hold stays.
    c10::cuda::CUDACachingAllocator::emptyCache();
    c10::cuda::CUDACachingAllocator::resetPeakStats(device.has_index() ? device.index() : 0);
  }
#else
  (void)device;
#endif
}

double peak_memory_mib(const torch::Device& device) {
#ifdef SFVO_BENCH_CUDA_STATS
  if (device.is_cuda()) {
    const auto stats = c10::cuda::CUDACachingAllocator::getDeviceStats(device.has_index() ? device.index() : 0);
    return static_cast<double>(stats.allocated_bytes[0].peak) / (1 << 20);  // 0: StatType::AGGREGATE
  }
#else
  (void)device;
#endif
  return -1.0;
}

double peak_reserved_mib(const torch::Device& device) {
#ifdef SFVO_BENCH_CUDA_STATS
  if (device.is_cuda()) {
    const auto stats = c10::cuda::CUDACachingAllocator::getDeviceStats(device.has_index() ? device.index() : 0);
    return static_cast<double>(stats.reserved_bytes[0].peak) / (1 << 20);
  }
#else
  (void)device;
#endif
  return -1.0;
}

torch::Tensor random_texture(int64_t batch, const Size& size, const torch::Device& device) {
  namespace F = torch::nn::functional;
  const auto noise = torch::rand({batch, 3, size.height / 4, size.width / 4});
  return (F::interpolate(noise, F::InterpolateFuncOptions()
                                    .size(std::vector<int64_t>{size.height, size.width})
                                    .mode(torch::kBilinear)
                                    .align_corners(false)) *
          255)
      .to(device);
}

}  // namespace sfvo::bench
