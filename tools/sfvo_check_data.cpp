// sfvo_check_data: reads stereo sequences the way training and inference will and reports what would
// break them (unreadable frames, swapped or unrectified pairs, a baseline in the wrong unit, gaps,
// missing ground truth), before a long run finds out (docs/datasets.md).
// --set values are whole JSON texts, as in sfvo_train.
#define CXXOPTS_VECTOR_DELIMITER '\0'
#include <cxxopts.hpp>

#include <iostream>
#include <string>
#include <vector>

#include "sfvo/config/experiment_config.h"
#include "sfvo/core/atomic_file.h"
#include "sfvo/core/cli_main.h"
#include "sfvo/core/error.h"
#include "sfvo/dataset/sequence_check.h"

namespace {

// The sequences to check: an experiment config's data sets, or one set named on the command line.
std::vector<sfvo::dataset::SequenceSet> sets_to_check(const cxxopts::ParseResult& args) {
  if (args.count("config")) {
    if (args.count("dataset")) throw sfvo::InputError("usage: expected --config or --dataset, got both (see --help)");
    const auto overrides = args.count("set") ? args["set"].as<std::vector<std::string>>() : std::vector<std::string>{};
    const auto config = sfvo::config::load_experiment_config(args["config"].as<std::string>(), overrides);
    std::vector<sfvo::dataset::SequenceSet> sets = config.data.train;
    sets.insert(sets.end(), config.data.validation.begin(), config.data.validation.end());
    return sets;
  }
  if (!args.count("dataset")) throw sfvo::InputError("usage: expected --config FILE or --dataset KIND, got neither (see --help)");
  sfvo::dataset::SequenceSet set;
  set.dataset = args["dataset"].as<std::string>();
  set.root = args["root"].as<std::string>();
  set.rig = args["rig"].as<std::string>();
  set.sequences = args["sequence"].as<std::vector<std::string>>();
  if (set.dataset != "rig" && set.sequences == std::vector<std::string>{""}) {
    throw sfvo::InputError("usage: expected --sequence for --dataset " + set.dataset + ", got none (see --help)");
  }
  return {set};
}

}  // namespace

int main(int argc, char** argv) {
  cxxopts::Options cli("sfvo_check_data", "Checks stereo sequences before training or inference");
  cli.add_options()
      ("config", "check every data.train and data.validation sequence of this experiment config", cxxopts::value<std::string>())
      ("set", "override a config key, as in sfvo_train (repeatable)", cxxopts::value<std::vector<std::string>>())
      ("dataset", "or one dataset: kitti, kitti-gray, kitti-color, euroc, rig", cxxopts::value<std::string>())
      ("root", "its root folder", cxxopts::value<std::string>()->default_value(""))
      ("sequence", "a sequence (repeatable)", cxxopts::value<std::vector<std::string>>()->default_value(""))
      ("rig", "the rig JSON for --dataset rig", cxxopts::value<std::string>()->default_value(""))
      ("image-stride", "decode the images of every n-th frame", cxxopts::value<size_t>()->default_value("1"))
      ("stereo-probes", "frames whose stereo pairs are matched to check the rectification",
       cxxopts::value<size_t>()->default_value("8"))
      ("json", "write the reports as JSON to this file", cxxopts::value<std::string>())
      ("h,help", "this help");
  return sfvo::run_main<cxxopts::exceptions::exception>("sfvo_check_data", [&]() -> int {
    const auto args = cli.parse(argc, argv);
    if (args.count("help")) {
      std::cout << cli.help() << "\n";
      return 0;
    }
    sfvo::dataset::SequenceCheckOptions options;
    options.image_stride = args["image-stride"].as<size_t>();
    options.stereo_probe_frames = args["stereo-probes"].as<size_t>();
    if (options.image_stride < 1) throw sfvo::InputError("--image-stride: expected >= 1, got 0");

    const auto reports = sfvo::dataset::check_sequence_sets(sets_to_check(args), options);
    size_t broken = 0;
    nlohmann::json all = nlohmann::json::array();
    for (const auto& report : reports) {
      std::cout << sfvo::dataset::format_sequence_report(report) << std::flush;
      all.push_back(sfvo::dataset::to_json(report));
      if (!report.ok()) ++broken;
    }
    if (args.count("json")) {
      sfvo::write_file_atomically(args["json"].as<std::string>(), [&](std::ostream& out) { out << all.dump(2) << "\n"; });
    }
    std::cout << "sfvo_check_data: " << reports.size() - broken << " of " << reports.size() << " sequences usable\n";
    return broken == 0 ? 0 : 2;
  });
}
