#include <cstdio>
#include <sstream>

#include "sfvo/core/cuda_memory.h"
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

// Cached blocks of earlier rows (a graph's pool among them) would count in this row's reservation;
// what live tensors and graphs hold stays.
void reset_peak_memory(const torch::Device& device) { reset_cuda_memory_peaks(device); }

double peak_memory_mib(const torch::Device& device) { return cuda_memory_peaks(device).allocated_mib; }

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
