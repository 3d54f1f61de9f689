#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "sfvo/core/heap_reuse.h"

int main(int argc, char* argv[]) {
  // Tests run one case per process under CTest with -j2: one intra-op thread each keeps the two
  // cores from being oversubscribed and makes float reductions reproducible.
  torch::set_num_threads(1);
  // As the programs run: a test of CPU speed or memory then sees what a user sees.
  sfvo::keep_freed_memory_for_reuse();
  return Catch::Session().run(argc, argv);
}
