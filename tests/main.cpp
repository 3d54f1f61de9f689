#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>
#include <torch/torch.h>

int main(int argc, char* argv[]) {
  // Tests run one case per process under CTest with -j2: one intra-op thread each keeps the two
  // cores from being oversubscribed and makes float reductions reproducible.
  torch::set_num_threads(1);
  return Catch::Session().run(argc, argv);
}
