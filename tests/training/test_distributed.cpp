#include <catch2/catch.hpp>

#include <netinet/in.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <map>

#include "sfvo/core/error.h"
#include "sfvo/training/distributed.h"
#include "sfvo/training/trainer.h"
#include "tests/support.h"
#include "tests/training/tiny_task.h"

extern char** environ;

using namespace sfvo::training;

namespace {

// A TCP port that was free a moment ago (bound to port 0 and released).
int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
  socklen_t length = sizeof(addr);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &length);
  ::close(fd);
  return ntohs(addr.sin_port);
}

pid_t spawn_rank(int rank, int world, int port, const std::string& params, const std::string& dir) {
  std::vector<std::string> env_strings;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry = *e;
    if (entry.rfind("RANK=", 0) == 0 || entry.rfind("WORLD_SIZE=", 0) == 0 || entry.rfind("MASTER_", 0) == 0 ||
        entry.rfind("LOCAL_RANK=", 0) == 0 || entry.rfind("OMP_NUM_THREADS=", 0) == 0) {
      continue;
    }
    env_strings.push_back(entry);
  }
  env_strings.push_back("RANK=" + std::to_string(rank));
  env_strings.push_back("WORLD_SIZE=" + std::to_string(world));
  env_strings.push_back("MASTER_ADDR=127.0.0.1");
  env_strings.push_back("MASTER_PORT=" + std::to_string(port));
  env_strings.push_back("OMP_NUM_THREADS=1");
  std::vector<char*> envp;
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::string program = SFVO_TEST_DISTRIBUTED_RANK;
  std::vector<char*> argv = {program.data(), const_cast<char*>(params.c_str()), const_cast<char*>(dir.c_str()), nullptr};
  pid_t pid = 0;
  REQUIRE(::posix_spawn(&pid, program.c_str(), nullptr, nullptr, argv.data(), envp.data()) == 0);
  return pid;
}

std::map<std::string, torch::Tensor> read_params(const std::string& path) {
  torch::serialize::InputArchive archive;
  archive.load_from(path);
  std::map<std::string, torch::Tensor> out;
  for (const char* key : {"w1", "b1", "w2", "b2"}) archive.read(key, out[key]);
  return out;
}

}  // namespace

TEST_CASE("two Gloo ranks on loopback end with the parameters of one process on the combined batch",
          "[training][distributed]") {
  if (!Distributed::has_gloo()) {
    sfvo::test::skip_without_dependency("this build has no Gloo backend (apt-get install libgloo-dev)");
    return;
  }
  const std::string dir = sfvo::test::make_temp_dir("ddp");
  const int port = free_port();
  const pid_t rank0 = spawn_rank(0, 2, port, dir + "/rank0.pt", dir + "/run");
  const pid_t rank1 = spawn_rank(1, 2, port, dir + "/rank1.pt", dir + "/run");
  int status0 = 0, status1 = 0;
  ::waitpid(rank0, &status0, 0);
  ::waitpid(rank1, &status1, 0);
  REQUIRE(WIFEXITED(status0));
  REQUIRE(WIFEXITED(status1));
  REQUIRE(WEXITSTATUS(status0) == 0);
  REQUIRE(WEXITSTATUS(status1) == 0);

  // The same run in one process: rank 0's initialisation, the whole batch of 8 per step.
  TrainingOptions options;
  options.epochs = 1;
  options.batch_size = 8;
  options.lr = 1e-2;
  options.device = "cpu";
  options.progress = ProgressMode::kNever;
  options.checkpoint_every_steps = 0;
  options.output_dir = dir + "/single";
  torch::manual_seed(100);
  sfvo::test::TinyModel model(0.0);
  const torch::Tensor initial = model.net->fc1->weight.detach().clone();
  sfvo::test::TinyStream stream(4, 8, 3);
  auto task = make_training_task(model, stream);
  REQUIRE(Trainer(options, "{}").fit(*task).status == TrainStatus::kCompleted);
  const std::map<std::string, torch::Tensor> single = {{"w1", model.net->fc1->weight}, {"b1", model.net->fc1->bias},
                                                       {"w2", model.net->fc2->weight}, {"b2", model.net->fc2->bias}};

  const auto p0 = read_params(dir + "/rank0.pt");
  const auto p1 = read_params(dir + "/rank1.pt");
  for (const auto& [key, value] : single) {
    INFO(key);
    CHECK(torch::equal(p0.at(key), p1.at(key)));  // the ranks agree exactly
    CHECK(sfvo::test::max_abs_diff(p0.at(key), value) < 1e-6);
  }
  CHECK(sfvo::test::max_abs_diff(single.at("w1"), initial) > 1e-3);  // training moved the weights
  // The collectives directly: mean of (rank + 1) * index over ranks 0 and 1 is 1.5 * index.
  for (const std::string file : {"/rank0.pt", "/rank1.pt"}) {
    torch::serialize::InputArchive archive;
    archive.load_from(dir + file);
    torch::Tensor averaged, sum, max;
    archive.read("averaged", averaged);
    archive.read("sum", sum);
    archive.read("max", max);
    const torch::Tensor expected = torch::cat({torch::arange(5), torch::arange(17), torch::arange(3), torch::zeros({2})}).to(torch::kFloat) * 1.5;
    expected.narrow(0, 25, 2).zero_();
    CHECK(torch::allclose(averaged, expected));
    CHECK(torch::equal(sum, torch::full({2}, 3.0, torch::kFloat64)));
    CHECK(torch::equal(max, torch::full({2}, 2.0, torch::kFloat64)));
  }
  // Only rank 0 wrote the run's files.
  CHECK(std::filesystem::exists(dir + "/run/checkpoint.pt"));
}

TEST_CASE("the distributed environment names a malformed variable", "[training][distributed]") {
  ::setenv("WORLD_SIZE", "2", 1);
  ::setenv("RANK", "2", 1);
  ::setenv("MASTER_ADDR", "127.0.0.1", 1);
  ::setenv("MASTER_PORT", "29500", 1);
  CHECK_THROWS_WITH(DistributedEnv::from_environment(),
                    Catch::Matchers::Equals("environment variable RANK: expected an integer in [0, 1], got \"2\""));
  ::setenv("RANK", "1", 1);
  ::setenv("MASTER_PORT", "http", 1);
  CHECK_THROWS_WITH(DistributedEnv::from_environment(), Catch::Matchers::Contains("MASTER_PORT: expected an integer"));
  ::setenv("MASTER_PORT", "29500", 1);
  const DistributedEnv env = DistributedEnv::from_environment();
  CHECK(env.rank == 1);
  CHECK(env.local_rank == 1);
  CHECK(env.world_size == 2);
  for (const char* name : {"WORLD_SIZE", "RANK", "MASTER_ADDR", "MASTER_PORT"}) ::unsetenv(name);
  CHECK(DistributedEnv::from_environment().world_size == 1);
}

TEST_CASE("shards are contiguous and cover every item once", "[training][distributed]") {
  CHECK(shard_range(10, 0, 3) == std::pair<int64_t, int64_t>{0, 4});
  CHECK(shard_range(10, 1, 3) == std::pair<int64_t, int64_t>{4, 7});
  CHECK(shard_range(10, 2, 3) == std::pair<int64_t, int64_t>{7, 10});
  CHECK(local_batch_size(8, 2) == 4);
  CHECK_THROWS_WITH(local_batch_size(6, 4), Catch::Matchers::Contains("training.batch_size = 6 violates divisible"));
}
