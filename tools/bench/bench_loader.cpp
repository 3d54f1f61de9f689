// sfvo_bench loader: samples/s of the prefetching loader on a sequence.
#include "sfvo/core/error.h"
#include "sfvo/dataset/loader.h"
#include "sfvo/dataset/open_sequence.h"
#include "tools/bench/benchmarks.h"

#include <cxxopts.hpp>

#include <cstdio>

namespace sfvo::bench {

int run_loader(int argc, char** argv) {
  cxxopts::Options cli("sfvo_bench loader", "Throughput of the prefetching stereo-pair loader");
  cli.add_options()
      ("dataset", "kitti, kitti-gray, kitti-color, euroc or rig", cxxopts::value<std::string>()->default_value("kitti"))
      ("root", "dataset root", cxxopts::value<std::string>())
      ("sequence", "sequence", cxxopts::value<std::string>()->default_value("00"))
      ("rig", "rig JSON for --dataset rig", cxxopts::value<std::string>()->default_value(""))
      ("workers", "worker threads", cxxopts::value<int>()->default_value("2"))
      ("batch-size", "batch size", cxxopts::value<int>()->default_value("4"))
      ("width", "sample width (0: image width rounded to 32)", cxxopts::value<int>()->default_value("0"))
      ("height", "sample height (0: image height rounded to 32)", cxxopts::value<int>()->default_value("0"))
      ("augment", "photometric augmentation")
      ("h,help", "usage");
  const auto args = cli.parse(argc, argv);
  if (printed_help(cli, args)) return 0;
  if (!args.count("root")) throw InputError("--root: expected a dataset root, got none");
  std::shared_ptr<const dataset::StereoSequence> sequence =
      dataset::open_sequence(args["dataset"].as<std::string>(), args["root"].as<std::string>(),
                             args["sequence"].as<std::string>(), args["rig"].as<std::string>());
  dataset::SampleOptions sample_options;
  sample_options.width = args["width"].as<int>();
  sample_options.height = args["height"].as<int>();
  sample_options.augment = args.count("augment") > 0;
  auto data = std::make_shared<dataset::StereoPairDataset>(
      std::vector<std::shared_ptr<const dataset::StereoSequence>>{sequence}, sample_options);
  dataset::LoaderOptions options;
  options.workers = args["workers"].as<int>();
  options.batch_size = args["batch-size"].as<int>();
  dataset::PrefetchLoader loader(data, options);
  size_t samples = 0;
  while (auto batch = loader.next()) samples += static_cast<size_t>(batch->size());
  std::printf("loader: %s, %zu samples, %d workers, batch %d: %.1f samples/s\n", sequence->name().c_str(), samples,
              options.workers, options.batch_size, loader.samples_per_second());
  return 0;
}

}  // namespace sfvo::bench
