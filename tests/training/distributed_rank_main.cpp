// One rank of the distributed equivalence test (tests/training/test_distributed.cpp): trains the
// tiny task for a few steps in a c10d group from RANK/WORLD_SIZE/MASTER_ADDR/MASTER_PORT and writes
// its final parameters to argv[1] (a torch archive). Exit code 0 on success, 1 on any error.
#include <cstdio>
#include <exception>

#include "sfvo/training/distributed.h"
#include "sfvo/training/trainer.h"
#include "tests/training/tiny_task.h"

int main(int argc, char** argv) {
  try {
    if (argc != 3) throw std::invalid_argument("usage: sfvo_test_distributed_rank PARAMS_OUT OUTPUT_DIR");
    using namespace sfvo::training;
    const DistributedEnv env = DistributedEnv::from_environment();
    auto group = Distributed::connect(env, torch::kCPU, std::chrono::seconds(60));
    TrainingOptions options;
    options.epochs = 1;
    options.batch_size = 8;
    options.lr = 1e-2;
    options.device = "cpu";
    options.progress = ProgressMode::kNever;
    options.checkpoint_every_steps = 0;
    options.output_dir = argv[2];
    // Each rank initialises differently: the broadcast from rank 0 must make them equal.
    torch::manual_seed(100 + env.rank);
    sfvo::test::TinyModel model(0.0);
    sfvo::test::TinyStream stream(4, options.batch_size, 3, group->rank(), group->world_size());
    auto task = make_training_task(model, stream);
    const TrainResult result = Trainer(options, "{}", group).fit(*task);
    if (result.status != TrainStatus::kCompleted) throw std::runtime_error(result.message);
    torch::serialize::OutputArchive archive;
    for (const auto& item : model.module().named_parameters()) archive.write(item.key() == "fc1.weight" ? "w1" :
        item.key() == "fc1.bias" ? "b1" : item.key() == "fc2.weight" ? "w2" : "b2", item.value().detach());
    archive.save_to(argv[1]);
    return 0;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "rank: %s\n", error.what());
    return 1;
  }
}
