#pragma once

// One function per `sfvo_bench <name>` subcommand; each parses its own flags and prints figures.

#include <cxxopts.hpp>
#include <torch/torch.h>

#include <cstdint>
#include <string>
#include <vector>

namespace sfvo::bench {

int run_pnp(int argc, char** argv);
int run_match(int argc, char** argv);
int run_loader(int argc, char** argv);
int run_precision(int argc, char** argv);
int run_train(int argc, char** argv);
int run_sfvo(int argc, char** argv);
int run_e2e(int argc, char** argv);
int run_matmul(int argc, char** argv);
int run_attention(int argc, char** argv);

/// Prints the subcommand's help where --help was asked, and says whether it did.
bool printed_help(cxxopts::Options& options, const cxxopts::ParseResult& args);

struct Size {
  int64_t height, width;
};

/// "HxW[,HxW...]". Throws InputError otherwise.
std::vector<Size> parse_sizes(const std::string& text);
/// Comma-separated items.
std::vector<std::string> split(const std::string& text);
/// Peak GPU memory since the last reset, MiB (-1 on the CPU or without CUDA statistics).
void reset_peak_memory(const torch::Device& device);
double peak_memory_mib(const torch::Device& device);
/// A smooth random texture [B, 3, H, W] in [0, 255] on `device` (1/8 features can localise it).
torch::Tensor random_texture(int64_t batch, const Size& size, const torch::Device& device);

}  // namespace sfvo::bench
