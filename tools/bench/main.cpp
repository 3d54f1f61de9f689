// sfvo_bench <benchmark> [flags]: prints measured figures; it asserts nothing.
#include <cxxopts.hpp>

#include <cstdio>
#include <functional>
#include <map>
#include <string>

#include "sfvo/core/cli_main.h"
#include "tools/bench/benchmarks.h"

int main(int argc, char** argv) {
  const std::map<std::string, std::function<int(int, char**)>> benchmarks = {
      {"pnp", sfvo::bench::run_pnp},
      {"match", sfvo::bench::run_match},
      {"train", sfvo::bench::run_train},
      {"sfvo", sfvo::bench::run_sfvo},
      {"e2e", sfvo::bench::run_e2e},
      {"matmul", sfvo::bench::run_matmul},
      {"attention", sfvo::bench::run_attention},
#ifdef SFVO_FULL_BUILD
      {"loader", sfvo::bench::run_loader},
      {"precision", sfvo::bench::run_precision},
#endif
  };
  auto usage = [&](FILE* stream) {
    std::fprintf(stream, "usage: sfvo_bench <benchmark> [--help]; benchmarks:");
    for (const auto& entry : benchmarks) std::fprintf(stream, " %s", entry.first.c_str());
    std::fprintf(stream, "\n");
  };
  if (argc >= 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    usage(stdout);
    return 0;
  }
  const auto found = argc < 2 ? benchmarks.end() : benchmarks.find(argv[1]);
  if (found == benchmarks.end()) {
    usage(stderr);
    return 2;
  }
  // The figures are those of the programs, which all run under run_main (its heap setting included).
  return sfvo::run_main<cxxopts::exceptions::exception>("sfvo_bench",
                                                        [&] { return found->second(argc - 1, argv + 1); });
}
