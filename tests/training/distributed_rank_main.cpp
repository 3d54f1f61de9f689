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
    // The collectives themselves: a gradient of (rank + 1) averages to 1.5 over two ranks, spread
    // over several buckets (a 64-byte bucket size splits the three tensors); sum and max.
    std::vector<torch::Tensor> parameters;
    for (int64_t n : {5, 17, 3}) {
      torch::Tensor p = torch::zeros({n}, torch::requires_grad());
      p.mutable_grad() = torch::full({n}, static_cast<float>(group->rank() + 1)) * torch::arange(n).to(torch::kFloat);
      parameters.push_back(p);
    }
    parameters.push_back(torch::zeros({2}, torch::requires_grad()));  // no gradient on any rank
    group->average_gradients(parameters, 64);
    archive.write("averaged", torch::cat({parameters[0].grad(), parameters[1].grad(), parameters[2].grad(), parameters[3].grad()}));
    torch::Tensor sum = torch::full({2}, static_cast<double>(group->rank() + 1), torch::kFloat64);
    torch::Tensor max = sum.clone();
    group->all_reduce_sum(sum);
    group->all_reduce_max(max);
    archive.write("sum", sum);
    archive.write("max", max);
    archive.save_to(argv[1]);
    return 0;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "rank: %s\n", error.what());
    return 1;
  }
}
